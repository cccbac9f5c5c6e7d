//! `mtdata manpages -o DIR`: a man page per command (clap_mangen), from the
//! same clap definitions as `--help`.

use std::path::PathBuf;

use anyhow::Context;

/// Write man pages: mtdata.1, and mtdata-COMMAND.1 for every subcommand.
///
/// Example (then `man mtdata-ingest`):
///   mtdata manpages -o ~/.local/share/man/man1
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct ManpagesArgs {
    /// The folder to write the pages into (created if missing).
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
}

pub fn run(args: ManpagesArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("cannot create {}", args.output.display()))?;
    let command = super::command();
    clap_mangen::generate_to(command, &args.output)
        .with_context(|| format!("cannot write the man pages into {}", args.output.display()))?;
    let pages = std::fs::read_dir(&args.output)?
        .filter_map(Result::ok)
        .filter(|e| e.path().extension().is_some_and(|x| x == "1"))
        .count();
    if !super::report::quiet() {
        super::report::done(format!(
            "wrote {pages} man pages into {}",
            args.output.display()
        ));
    }
    Ok(())
}
