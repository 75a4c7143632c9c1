//! Output paths, checked before any work starts: a render that runs for an
//! hour must not fail at its end because `-o` names a directory, a folder
//! that does not exist or a format it cannot write.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The file a command writes, given `flag`'s value (or `None`) and the
/// default name. A value that is a directory, or ends in `/`, means the
/// default name inside it (created if missing).
pub fn file_in(value: Option<&Path>, default_name: &Path) -> Result<PathBuf> {
    match value {
        None => Ok(default_name.to_path_buf()),
        Some(p) if names_directory(p) => {
            std::fs::create_dir_all(p)
                .with_context(|| format!("cannot create the directory {}", p.display()))?;
            Ok(p.join(default_name.file_name().unwrap_or(default_name.as_os_str())))
        }
        Some(p) => Ok(p.to_path_buf()),
    }
}

fn names_directory(p: &Path) -> bool {
    p.is_dir()
        || p.as_os_str()
            .to_string_lossy()
            .ends_with(std::path::MAIN_SEPARATOR)
}

/// Refuses, before the work, an output file that cannot be written: a
/// directory, a folder that does not exist or is read-only, or an extension
/// other than `extensions` (the format is chosen by the name, so
/// `out.jpg` must not silently hold EXR bytes).
pub fn check_file(path: &Path, flag: &str, extensions: &[&str]) -> Result<()> {
    let shown = path.display();
    if path.is_dir() {
        bail!(
            "{flag} {shown}: is a directory; give a file name, or end it with / to write inside it"
        );
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !extensions.is_empty() && !ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
        let list: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
        bail!(
            "{flag} {shown}: this command writes {}; give a name ending in {}",
            formats(extensions),
            list.join(" or ")
        );
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    check_writable_dir(folder).with_context(|| format!("{flag} {shown}"))
}

/// [`check_file`] for a flag that may be absent.
pub fn check_optional(path: Option<&Path>, flag: &str, extensions: &[&str]) -> Result<()> {
    path.map_or(Ok(()), |p| check_file(p, flag, extensions))
}

/// [`prepare_dir`] for a flag that may be absent.
pub fn prepare_optional_dir(path: Option<&Path>, flag: &str) -> Result<()> {
    path.map_or(Ok(()), |p| prepare_dir(p, flag))
}

/// Creates the output directory `path` now, or refuses it if it is a file.
pub fn prepare_dir(path: &Path, flag: &str) -> Result<()> {
    let shown = path.display();
    if path.exists() && !path.is_dir() {
        bail!("{flag} {shown}: is a file; give a directory for the outputs");
    }
    std::fs::create_dir_all(path)
        .with_context(|| format!("{flag} {shown}: cannot create the directory"))?;
    check_writable_dir(path).with_context(|| format!("{flag} {shown}"))
}

fn check_writable_dir(dir: &Path) -> Result<()> {
    if !dir.is_dir() {
        bail!("the directory {} does not exist", dir.display());
    }
    tempfile::Builder::new()
        .prefix(".rendeq-write-test")
        .tempfile_in(dir)
        .map(drop)
        .with_context(|| format!("cannot write into the directory {}", dir.display()))
}

fn formats(extensions: &[&str]) -> String {
    let names: Vec<&str> = extensions
        .iter()
        .map(|e| match *e {
            "exr" => "OpenEXR",
            "png" => "PNG",
            "json" => "JSON",
            "xml" => "XML",
            "state" => "a render state",
            other => other,
        })
        .collect();
    names.join(" or ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_means_the_default_name_inside_it() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let def = Path::new("cornell.exr");
        assert_eq!(file_in(Some(d), def).unwrap(), d.join("cornell.exr"));
        let slash = PathBuf::from(format!("{}/new/", d.display()));
        assert_eq!(
            file_in(Some(&slash), def).unwrap(),
            d.join("new/cornell.exr")
        );
        assert!(d.join("new").is_dir());
        assert_eq!(file_in(None, def).unwrap(), def);
    }

    #[test]
    fn unwritable_outputs_are_refused_up_front() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let err = |p: &Path, ext: &[&str]| format!("{:#}", check_file(p, "-o", ext).unwrap_err());
        assert!(err(d, &["exr"]).contains("is a directory"));
        assert!(err(&d.join("out.jpg"), &["exr"]).contains("ending in .exr"));
        assert!(err(&d.join("missing/out.exr"), &["exr"]).contains("does not exist"));
        check_file(&d.join("out.EXR"), "-o", &["exr"]).unwrap();
        let file = d.join("afile");
        std::fs::write(&file, "x").unwrap();
        assert!(format!("{:#}", prepare_dir(&file, "--out").unwrap_err()).contains("is a file"));
        prepare_dir(&d.join("report"), "--out").unwrap();
    }
}
