//! What the import tests share: where Debian's `assimp-testmodels` are, and the rule for when
//! they are missing.

#![allow(
    dead_code,
    unreachable_pub,
    reason = "each test file uses part of this module"
)]

use std::path::{Path, PathBuf};

/// The models' folder: `MESHCOLORS_ASSIMP_MODELS`, or where Debian's `assimp-testmodels`
/// installs them.
pub fn models_dir() -> PathBuf {
    std::env::var_os("MESHCOLORS_ASSIMP_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/share/assimp/models"))
}

/// The models' folder if it has the OBJ and glTF2 folders. Else: with
/// `MESHCOLORS_REQUIRE_ASSETS=1` the test fails; otherwise it prints a skip line naming
/// `test` and the reason, and the caller returns.
pub fn require_models(test: &str) -> Option<PathBuf> {
    let dir = models_dir();
    let missing: Vec<String> = ["OBJ", "glTF2"]
        .iter()
        .filter(|d| !dir.join(d).is_dir())
        .map(|d| dir.join(d).display().to_string())
        .collect();
    if missing.is_empty() {
        return Some(dir);
    }
    let reason = format!(
        "{} missing (install the Debian package assimp-testmodels, or set \
         MESHCOLORS_ASSIMP_MODELS)",
        missing.join(" and ")
    );
    if std::env::var("MESHCOLORS_REQUIRE_ASSETS").is_ok_and(|v| v == "1") {
        panic!("{test}: MESHCOLORS_REQUIRE_ASSETS=1 but {reason}");
    }
    eprintln!("skipped {test}: {reason}");
    None
}

/// Every `.obj`, `.gltf` and `.glb` file (any case) under `dir`'s `OBJ` and `glTF2` folders,
/// sorted.
pub fn model_files(dir: &Path) -> Vec<PathBuf> {
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(d) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| {
                let x = x.to_string_lossy().to_ascii_lowercase();
                x == "obj" || x == "gltf" || x == "glb"
            }) {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(&dir.join("OBJ"), &mut out);
    walk(&dir.join("glTF2"), &mut out);
    out.sort();
    out
}

/// `path` relative to the models' folder `dir`, with `/` separators, for tables and messages.
pub fn relative(dir: &Path, path: &Path) -> String {
    path.strip_prefix(dir)
        .unwrap_or(path)
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// Asserts the [`Asset`](meshcolors_asset::Asset) contract: faces index positions and repeat
/// no vertex, every position is used and finite, per-face arrays have one entry per face,
/// UVs and colors are finite, materials and images are in range, images hold their texels,
/// the summary counts the triangles, and the core builds a topology from it.
pub fn check_contract(a: &meshcolors_asset::Asset) {
    let n = a.positions.len();
    let name = &a.source;
    a.check_contract().unwrap_or_else(|e| panic!("{e}"));
    let topo = meshcolors_asset::import::to_topology(a)
        .unwrap_or_else(|e| panic!("{name}: the core refuses the import: {e}"));
    assert_eq!(topo.vertex_count() as usize, n);
}
