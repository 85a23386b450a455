//! The committed split file (`training/split.json`): which walks train, validate and test in each
//! experiment. File names are relative to the shared data folder (`../shared/data`).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The parts of one experiment.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Experiment {
    /// What is held out, and why.
    pub description: String,
    /// Training walks (the standardisation statistics come from these only).
    pub train: Vec<String>,
    /// Validation walks (model selection, early stopping).
    pub val: Vec<String>,
    /// Test walks (reported once).
    pub test: Vec<String>,
}

impl Experiment {
    /// The parts in a fixed order: `("train", ..), ("val", ..), ("test", ..)`.
    pub fn parts(&self) -> [(&'static str, &[String]); 3] {
        [("train", &self.train), ("val", &self.val), ("test", &self.test)]
    }
}

/// The whole split file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SplitFile {
    /// Format version (1).
    pub version: u32,
    /// Where the file names are rooted, relative to the repository root (`../shared/data`).
    pub root: String,
    /// Experiments by name (`a`, `b1` ... `b5`, `c`).
    pub experiments: BTreeMap<String, Experiment>,
}

/// Why a split file could not be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SplitError {
    /// Not valid JSON of the expected shape.
    #[error("split file: {0}")]
    Parse(String),
    /// No experiment of that name.
    #[error("no experiment '{0}' in the split file")]
    UnknownExperiment(String),
    /// A walk in two parts of one experiment (a leak).
    #[error("experiment {experiment}: {file} is in more than one part")]
    Overlap {
        /// Experiment name.
        experiment: String,
        /// The walk.
        file: String,
    },
}

impl SplitFile {
    /// Parses and checks the split (no walk in two parts of an experiment).
    pub fn parse(text: &str) -> Result<Self, SplitError> {
        let s: SplitFile = serde_json::from_str(text).map_err(|e| SplitError::Parse(e.to_string()))?;
        for (name, e) in &s.experiments {
            let mut seen = std::collections::BTreeSet::new();
            for (_, files) in e.parts() {
                for f in files {
                    if !seen.insert(f.as_str()) {
                        return Err(SplitError::Overlap { experiment: name.clone(), file: f.clone() });
                    }
                }
            }
        }
        Ok(s)
    }

    /// The experiment called `name`.
    pub fn experiment(&self, name: &str) -> Result<&Experiment, SplitError> {
        self.experiments.get(name).ok_or_else(|| SplitError::UnknownExperiment(name.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses_leaks() {
        let ok = r#"{"version":1,"root":"../shared/data","experiments":{"a":{"description":"","train":["x"],"val":["y"],"test":["z"]}}}"#;
        let s = SplitFile::parse(ok).unwrap();
        assert_eq!(s.experiment("a").unwrap().parts()[2].1, ["z".to_string()]);
        assert!(matches!(s.experiment("q"), Err(SplitError::UnknownExperiment(_))));
        let leak = ok.replace(r#""z""#, r#""x""#);
        assert!(matches!(SplitFile::parse(&leak), Err(SplitError::Overlap { .. })));
    }

    /// The committed split: every experiment is leak-free; the IPIN experiments use all 40 walks.
    #[test]
    fn committed_split_is_consistent() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("training/split.json");
        let s = SplitFile::parse(&std::fs::read_to_string(path).unwrap()).unwrap();
        for name in ["a", "b1", "b2", "b3", "b4", "b5"] {
            let e = s.experiment(name).unwrap();
            assert_eq!(e.train.len() + e.val.len() + e.test.len(), 40, "{name}");
        }
        let c = s.experiment("c").unwrap();
        assert_eq!(c.train.len(), 40);
        // Leave one building out: each building wholly on one side; the mall's parts are
        // experiment c's (B1 validates, F1-F4 test).
        let (mall, ipin) = (s.experiment("lobo-mall").unwrap(), s.experiment("lobo-ipin").unwrap());
        assert_eq!(mall.train.len() + mall.val.len(), 40);
        assert!(mall.train.iter().chain(&mall.val).all(|f| f.starts_with("ipin2023/")));
        assert_eq!(mall.test, c.test);
        assert_eq!((ipin.train.clone(), ipin.val.clone()), (c.test.clone(), c.val.clone()));
        assert_eq!(ipin.test.len(), 40);
        // Test routes of the five folds cover the ten routes once.
        let mut routes: Vec<String> = (1..=5).flat_map(|i| s.experiment(&format!("b{i}")).unwrap().test.clone()).collect();
        routes.sort();
        routes.dedup();
        assert_eq!(routes.len(), 40);
        // Both buildings: a route fold's IPIN parts, the mall's tuning floor B1 split between
        // training and validation, its report floors F1-F4 the test (as experiment c's).
        for k in ["b3", "b4", "b5"] {
            let (b, both) = (s.experiment(k).unwrap(), s.experiment(&format!("both-{k}")).unwrap());
            let ipin = |v: &[String]| v.iter().filter(|f| f.starts_with("ipin2023/")).cloned().collect::<Vec<_>>();
            assert_eq!((ipin(&both.train), ipin(&both.val), ipin(&both.test)), (b.train.clone(), b.val.clone(), b.test.clone()), "{k}");
            let b1 = |v: &[String]| v.iter().filter(|f| f.contains("/site1/B1/")).count();
            assert_eq!((b1(&both.train), b1(&both.val), b1(&both.test)), (126, 31, 0), "{k}");
            assert_eq!(both.test[b.test.len()..], c.test[..], "{k}");
        }
        // Everything: every IPIN and mall walk trains or validates, none is tested; IPIN's
        // repetition 04 and a fifth of each mall floor validate.
        let all = s.experiment("all").unwrap();
        assert!(all.test.is_empty());
        assert_eq!(all.train.len() + all.val.len(), 40 + c.val.len() + c.test.len());
        assert!(all.val.iter().filter(|f| f.starts_with("ipin2023/")).all(|f| f.contains("repetition04")));
        for floor in ["B1", "F1", "F2", "F3", "F4"] {
            let on = |v: &[String]| v.iter().filter(|f| f.contains(&format!("/site1/{floor}/"))).count();
            assert_eq!(on(&all.val), (on(&all.train) + on(&all.val)) / 5, "{floor}: every fifth validates");
        }
    }
}
