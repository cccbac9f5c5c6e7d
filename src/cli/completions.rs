//! `mtdata completions SHELL`: a completion script for the shell, from the
//! same clap definitions as `--help` (clap_complete).

/// Print a shell completion script on stdout.
///
/// Install it where your shell looks for completions, for example:
///   bash:  mtdata completions bash \
///              > ~/.local/share/bash-completion/completions/mtdata
///   zsh:   mtdata completions zsh > ~/.zfunc/_mtdata
///          (with fpath+=~/.zfunc before compinit in ~/.zshrc)
///   fish:  mtdata completions fish > ~/.config/fish/completions/mtdata.fish
///   powershell:  mtdata completions powershell >> $PROFILE
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

pub fn run(args: CompletionsArgs) -> anyhow::Result<()> {
    let mut command = super::command();
    clap_complete::generate(
        args.shell,
        &mut command,
        "mtdata",
        &mut std::io::stdout().lock(),
    );
    Ok(())
}
