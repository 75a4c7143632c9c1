//! The bundled scenes (`scenes/` of the source tree), built into the binary:
//! `rendeq validate` and `rendeq bench` render them, and an installed
//! binary must not need the checkout it was built from.

use std::path::Path;

use anyhow::{Context, Result};

mod files {
    include!(concat!(env!("OUT_DIR"), "/bundled_scenes.rs"));
}

/// Every bundled file by its path under `scenes/`, and its bytes.
pub fn files() -> &'static [(&'static str, &'static [u8])] {
    files::FILES
}

/// The bundled scenes written out to a temporary directory, removed when
/// this is dropped.
pub struct BundledScenes {
    dir: tempfile::TempDir,
}

impl BundledScenes {
    pub fn extract() -> Result<Self> {
        let dir = tempfile::Builder::new()
            .prefix("rendeq-scenes-")
            .tempdir()
            .context("cannot create a temporary directory for the bundled scenes")?;
        for (name, bytes) in files() {
            let path = dir.path().join(name);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent)
                    .with_context(|| format!("cannot create {}", parent.display()))?;
            }
            std::fs::write(&path, bytes)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(Self { dir })
    }

    /// The directory that holds them, as `scenes/` holds them in the source.
    pub fn path(&self) -> &Path {
        self.dir.path()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_of_the_source_tree_is_bundled_as_it_is() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
        let b = BundledScenes::extract().unwrap();
        assert!(files().iter().any(|(n, _)| *n == "cornell.toml"));
        for (name, bytes) in files() {
            assert_eq!(std::fs::read(root.join(name)).unwrap(), *bytes, "{name}");
            assert_eq!(
                std::fs::read(b.path().join(name)).unwrap(),
                *bytes,
                "{name}"
            );
        }
    }
}
