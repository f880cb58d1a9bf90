// Helpers shared by the fuzz targets (included with `include!`, one copy per target).

/// A file of this process's own (one per target process), holding `data`, for loaders that
/// read a path; `name` gives the extension the loader looks at.
#[allow(dead_code)]
fn as_file(name: &str, data: &[u8]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("robosoc-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join(name);
    std::fs::write(&p, data).expect("writing the fuzz input file");
    p
}
