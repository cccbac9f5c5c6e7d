#![allow(clippy::unwrap_used)]

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;

use super::Target;
use crate::{AtomicDir, AtomicFile, Error, temp_path, write_atomic};

fn port(root: &Path) -> std::path::PathBuf {
    let port = root.join("session/head");
    fs::create_dir_all(&port).unwrap();
    fs::write(port.join("info.log"), "Type: Bottle;\n").unwrap();
    fs::write(port.join("data.log"), "0 1.0 2.0\n").unwrap();
    port
}

#[test]
fn an_output_that_is_an_input_is_refused_through_a_symlink() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("in.parquet");
    fs::write(&input, "PAR1").unwrap();
    let link = tmp.path().join("link.parquet");
    std::os::unix::fs::symlink(&input, &link).unwrap();
    let err = Target::file(&link).check(&[&input], true).unwrap_err();
    assert!(matches!(err, Error::IsInput { .. }), "{err}");
}

#[test]
fn an_output_inside_a_port_folder_of_an_input_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let port = port(tmp.path());
    let session = tmp.path().join("session");
    let err = Target::file(&port.join("data.log"))
        .check(&[&session], true)
        .unwrap_err();
    assert!(matches!(err, Error::InsideInput { .. }), "{err}");
    let err = Target::file(&port.join("new/x.parquet"))
        .check(&[&session], true)
        .unwrap_err();
    assert!(matches!(err, Error::InsideInput { .. }), "{err}");
    // Beside the ports, in the session folder itself, is allowed.
    Target::file(&session.join("x.parquet"))
        .check(&[&session], false)
        .unwrap();
}

#[test]
fn a_folder_output_that_holds_an_input_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("in.parquet");
    fs::write(&input, "PAR1").unwrap();
    let err = Target::dir(tmp.path(), |_| true)
        .check(&[&input], true)
        .unwrap_err();
    assert!(matches!(err, Error::HoldsInput { .. }), "{err}");
}

#[test]
fn existing_outputs_need_replace_and_must_be_ours() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.parquet");
    fs::write(&out, "not parquet").unwrap();
    let target = Target::file_of_kind(&out, b"PAR1");
    assert!(matches!(
        target.check(&[], false),
        Err(Error::Exists { .. })
    ));
    assert!(matches!(
        target.check(&[], true),
        Err(Error::NotOurs { .. })
    ));
    fs::write(&out, "PAR1...").unwrap();
    assert!(target.check(&[], true).unwrap().exists());

    let dir = tmp.path().join("plots");
    fs::create_dir(&dir).unwrap();
    let pngs = Target::dir(&dir, |p| p.extension().is_some_and(|e| e == "png"));
    // Empty folders count as absent.
    assert!(!pngs.check(&[], false).unwrap().exists());
    fs::write(dir.join("a.png"), "png").unwrap();
    assert!(matches!(pngs.check(&[], false), Err(Error::Exists { .. })));
    assert!(pngs.check(&[], true).unwrap().exists());
    fs::write(dir.join("notes.txt"), "mine").unwrap();
    let err = pngs.check(&[], true).unwrap_err();
    assert!(err.to_string().contains("`notes.txt`"), "{err}");
    assert!(matches!(
        Target::file(&dir).check(&[], true),
        Err(Error::WrongKind { .. })
    ));
}

/// The mode a plain `File::create` gets here, which is what the umask gives.
fn umask_mode(dir: &Path) -> u32 {
    let probe = dir.join("probe");
    fs::write(&probe, "").unwrap();
    fs::metadata(&probe).unwrap().permissions().mode() & 0o777
}

#[test]
fn atomic_files_get_the_umask_mode_or_keep_the_replaced_mode() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.bin");
    write_atomic(&out, b"one").unwrap();
    let mode = fs::metadata(&out).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, umask_mode(tmp.path()));
    fs::set_permissions(&out, fs::Permissions::from_mode(0o640)).unwrap();
    write_atomic(&out, b"two").unwrap();
    assert_eq!(fs::read(&out).unwrap(), b"two");
    assert_eq!(
        fs::metadata(&out).unwrap().permissions().mode() & 0o777,
        0o640
    );
}

#[test]
fn an_uncommitted_file_leaves_nothing_and_a_stale_temp_is_removed() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.bin");
    {
        use std::io::Write;
        let mut file = AtomicFile::create(&out).unwrap();
        file.write_all(b"partial").unwrap();
        assert!(temp_path(&out).exists());
    }
    assert!(!temp_path(&out).exists());
    assert!(!out.exists());
    // A killed run leaves its temporary file; the next run replaces it.
    fs::write(temp_path(&out), "stale").unwrap();
    write_atomic(&out, b"fresh").unwrap();
    assert!(!temp_path(&out).exists());
    assert_eq!(fs::read(&out).unwrap(), b"fresh");
}

#[test]
fn atomic_folders_replace_the_old_one_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("export");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("old.txt"), "old").unwrap();
    let dir = AtomicDir::create(&out).unwrap();
    fs::write(dir.path().join("new.txt"), "new").unwrap();
    assert!(out.join("old.txt").exists());
    dir.commit().unwrap();
    assert!(!out.join("old.txt").exists());
    assert_eq!(fs::read(out.join("new.txt")).unwrap(), b"new");
    let names: Vec<_> = fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("export")]);
    // Dropped unfinished: nothing is left but the earlier output.
    let dir = AtomicDir::create(&out).unwrap();
    fs::write(dir.path().join("half.txt"), "half").unwrap();
    drop(dir);
    assert!(!temp_path(&out).exists());
    assert!(out.join("new.txt").exists());
}
