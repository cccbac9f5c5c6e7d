//! The CLI's one overwrite policy. Every command that writes checks its
//! outputs here before it reads anything: an output that is an input, lies
//! inside an input recording or holds an input is refused; an existing output
//! is refused unless --force, and even then only when this command wrote it.
//! The checks themselves are `mtdata_output`'s; this module names the flag.

use std::path::{Path, PathBuf};

use mtdata_output::{Error, Target};

/// `--force`, shared by every command that writes.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct Force {
    /// Replace an existing output. Only an output of the same kind (one this command
    /// writes) is replaced, atomically; anything else is refused.
    #[arg(long)]
    pub force: bool,
}

/// Checks a Parquet output; returns the path to write (symlinks resolved).
/// A name that does not end in `.parquet` is refused: the file is Parquet
/// whatever its name, and a `y.csv` holding Parquet misleads every tool.
pub fn parquet(out: &Path, inputs: &[&Path], force: Force) -> anyhow::Result<PathBuf> {
    // What the output would clobber is said first; its name after.
    let checked = checked(Target::file_of_kind(out, b"PAR1"), inputs, force)?;
    if out.extension().is_none_or(|e| e != "parquet") {
        let stem = out.with_extension("parquet");
        let (p, csv) = (stem.display(), out.with_extension("csv"));
        let got = match out.extension() {
            Some(e) => format!("it ends in .{}", e.to_string_lossy()),
            None => "it has no extension".to_owned(),
        };
        anyhow::bail!(
            "{}: the output is a Parquet file, so its name must end in .parquet ({got}); write {p}, and for CSV convert it with polars (pl.read_parquet(\"{p}\").write_csv(\"{}\")) or DuckDB (COPY (FROM '{p}') TO '{}')",
            out.display(),
            csv.display(),
            csv.display()
        );
    }
    Ok(checked)
}

/// Checks a plain file output (a vocab written beside a dataset).
pub fn file(out: &Path, inputs: &[&Path], force: Force) -> anyhow::Result<PathBuf> {
    checked(Target::file(out), inputs, force)
}

/// Checks a folder output whose entries `owns` recognises as this command's.
pub fn dir(
    out: &Path,
    owns: mtdata_output::target::Owns,
    inputs: &[&Path],
    force: Force,
) -> anyhow::Result<PathBuf> {
    checked(Target::dir(out, owns), inputs, force)
}

/// Checks a folder that a command writes its own files into (a run folder)
/// against the inputs, and that it is a folder. Whether files already in it
/// may be replaced is the command's to decide: `train` replaces only its run
/// files, and only with --force.
pub fn own_files_dir(out: &Path, inputs: &[&Path]) -> anyhow::Result<PathBuf> {
    checked(Target::dir(out, |_| true), inputs, Force { force: true })
}

fn checked(target: Target, inputs: &[&Path], force: Force) -> anyhow::Result<PathBuf> {
    match target.check(inputs, force.force) {
        Ok(c) => Ok(c.path().to_path_buf()),
        Err(Error::Exists { path }) => Err(anyhow::anyhow!(
            "the output already exists; replace it with --force, or choose another output: {}",
            path.display()
        )),
        Err(e) => Err(e.into()),
    }
}
