#!/usr/bin/env python3
"""Prototype (docs/foot.md, commit b06fa71): heuristic drift elimination outside the Kalman filter.

The filter runs without drift elimination (`NO_HDE=1 foot_dump`); this rotates the stride vectors
of its stance positions by a heading offset that a scalar Kalman filter keeps (random walk `q`
degrees per stride, measurement `sigma` degrees), with the same rules as `foot::hde` (three
strides within 5°, the grid anchored on the first straight stretch, captured within 10°), so it
cannot teach the filter's gyroscope bias anything. Scored like `eval::foot_truth` (footprints
beyond 5 m, rotation fitted on the first 5 m). Numpy only.

    for w in 31 32 33 34 35 36 38 39 40; do NO_HDE=1 target/release/examples/foot_dump \\
        ../shared/data/foot-gcp/walk$w.csv.gz > /tmp/fd/n$w.csv; done
    python3 scripts/foot_hde_outside.py Q_DEG SIGMA_DEG [DIR]     # Q < 0: no drift elimination
"""
import numpy as np, sys
def wrap(a): return (a+np.pi)%(2*np.pi)-np.pi
def score(est, tru):
    de=np.diff(tru,axis=0); lt=np.hypot(*de.T); cum=np.concatenate([[0],np.cumsum(lt)])
    e=est-est[0]; t=tru-tru[0]
    m=(cum<=5.0)|(np.arange(len(cum))<=1); m[0]=False
    ang=np.angle(np.sum((t[m,0]+1j*t[m,1])*np.conj(e[m,0]+1j*e[m,1])))
    z=(e[:,0]+1j*e[:,1])*np.exp(1j*ang)
    d=np.abs(z-(t[:,0]+1j*t[:,1])); k=cum>5.0
    return 100*d[k]/cum[k]
def ohde(est, q_deg, sig_deg, n=3, tol=5, cap=10, minlen=0.5):
    d=np.diff(est,axis=0); L=np.hypot(*d.T); h=np.arctan2(d[:,1],d[:,0])
    off=0.0; P=0.0; ref=None; ring=[]; out=[est[0]]
    q=np.radians(q_deg)**2; R=np.radians(sig_deg)**2
    for i in range(len(d)):
        P+=q
        hc=h[i]+off
        out.append(out[-1]+L[i]*np.array([np.cos(hc),np.sin(hc)]))
        if L[i]<minlen: ring=[]; continue
        ring.append(hc); ring=ring[-n:]
        if len(ring)<n: continue
        mean=np.angle(np.sum(np.exp(1j*np.array(ring))))
        if np.any(np.abs(wrap(np.array(ring)-mean))>np.radians(tol)): continue
        step=np.pi/2
        if ref is None: ref=mean%step; continue
        nearest=ref+np.round((hc-ref)/step)*step
        r=wrap(nearest-hc)
        if abs(r)<=np.radians(cap):
            K=P/(P+R); off+=K*r; P*=(1-K)
    return np.array(out)
q=float(sys.argv[1]); sg=float(sys.argv[2]); DIR=sys.argv[3] if len(sys.argv) > 3 else '/tmp/fd'
for part,ws in [('tune',[31,33,35,38]),('test',[32,34,36,39,40])]:
    allp=[]; per=[]
    for w in ws:
        a=np.loadtxt(f'{DIR}/n{w}.csv',delimiter=',',skiprows=1)
        est=a[:,3:5]; tru=a[:,5:7]
        p=score(ohde(est,q,sg) if q>=0 else est,tru); allp+=list(p); per.append('%d:%.2f'%(w,np.percentile(p,75)))
    print(part,'p50 %.2f p75 %.2f p90 %.2f'%tuple(np.percentile(allp,[50,75,90])),' '.join(per))
