//! The texture files a scene reads, each once.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, ensure};

use crate::image_io::not_found_hint;
use crate::texture::{Encoding, Texture};

/// Textures by resolved path and encoding, so a file used by several
/// materials is read once.
#[derive(Default)]
pub(super) struct TextureCache(HashMap<(PathBuf, Encoding), Arc<Texture>>);

impl TextureCache {
    /// Loads `path` (colour: sRGB; data: linear); errors name the field and the path.
    pub(super) fn get(
        &mut self,
        path: &Path,
        field: &str,
        encoding: Encoding,
    ) -> Result<Arc<Texture>> {
        let key = (path.to_path_buf(), encoding);
        if let Some(t) = self.0.get(&key) {
            return Ok(t.clone());
        }
        ensure!(
            path.is_file(),
            "{field}: texture file {} not found{}",
            path.display(),
            not_found_hint(path)
        );
        let t = Arc::new(Texture::load_as(path, encoding).with_context(|| field.to_string())?);
        self.0.insert(key, t.clone());
        Ok(t)
    }

    /// The files read (in no particular order).
    pub(super) fn into_files(self) -> impl Iterator<Item = PathBuf> {
        self.0.into_keys().map(|(path, _)| path)
    }
}
