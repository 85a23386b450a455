// Locating `../shared/data`. Tests that need it run, never skip, when CI=true.
use std::path::PathBuf;

/// The shared data folder, or `None` (test skipped) when absent outside CI.
#[allow(dead_code)]
pub fn shared_data() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if p.is_dir() {
        return Some(p);
    }
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("../shared/data is missing but CI=true: these tests must run in CI");
    }
    eprintln!("skipping: ../shared/data not found");
    // Counted for the summary `npm test` prints at its end (scripts/test.mjs): a test that
    // skipped its data did not pass it.
    let name = std::thread::current().name().unwrap_or("?").to_string();
    let _ = std::fs::create_dir_all(env!("CARGO_TARGET_TMPDIR"));
    if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(SKIPPED_FILE)) {
        use std::io::Write;
        let _ = writeln!(f, "{name}");
    }
    None
}

/// Where the skipped data tests are listed, in the target's tmp folder (`target/tmp`).
pub const SKIPPED_FILE: &str = "skipped-data-tests.txt";

/// The 40 IPIN 2023 trial logs of `data` (`shared_data()`), sorted by name.
#[allow(dead_code)]
pub fn ipin_trials(data: &std::path::Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(data.join("ipin2023")).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    files
}

/// The CLI this package builds, run with `args` in the package's folder: (exit code, −1 for a
/// signal; stdout; stderr).
#[allow(dead_code)]
pub fn inav(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_inav")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// The IPIN trials of `data` on `routes` (e.g. `["Trial03"]`), sorted by name.
#[allow(dead_code)]
pub fn ipin_routes(data: &std::path::Path, routes: &[&str]) -> Vec<PathBuf> {
    ipin_trials(data).into_iter().filter(|p| routes.iter().any(|r| p.to_string_lossy().contains(&format!("Training{r}_")))).collect()
}

/// The mall's walks (`ms-indoor/site1/<floor>/*.txt.gz`) on `floors` (e.g. `["F1", "F2"]`),
/// sorted by path.
#[allow(dead_code)]
pub fn mall_walks(data: &std::path::Path, floors: &[&str]) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = floors
        .iter()
        .flat_map(|f| std::fs::read_dir(data.join("ms-indoor/site1").join(f)).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.to_string_lossy().ends_with(".txt.gz"))
        .collect();
    files.sort();
    files
}
