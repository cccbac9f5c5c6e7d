//! `mtdata doctor`: which Python is embedded, where it looks for packages,
//! and whether `rosbags` imports; with the exact command that fixes it.

use std::io::Write;

/// Check the embedded Python that reads ROS1 .bag and ROS2 .db3 recordings
/// (through the rosbags library): which libpython is loaded, its sys.path
/// (with the site-packages of the python3 on PATH or $VIRTUAL_ENV added when
/// the versions match), and whether rosbags and numpy import. Exits 1 with the
/// command that fixes it when rosbags is not usable. Native MCAP reading needs
/// no Python.
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct DoctorArgs {
    /// Print what was found as JSON on stdout (the exit status is the same).
    #[arg(long)]
    json: bool,
}

#[cfg(feature = "python")]
pub fn run(args: DoctorArgs) -> anyhow::Result<()> {
    use mtdata_bridge as python;
    let setup =
        python::setup().map_err(|e| anyhow::anyhow!("the embedded Python does not start: {e}"))?;
    let mut out = std::io::stdout().lock();
    if args.json {
        let imports = python::imports().map_err(|e| anyhow::anyhow!("{e}"))?;
        let usable = imports.rosbags.is_ok() && imports.numpy.is_ok();
        let fix = (!usable).then(|| python::fix_command(setup));
        let json = serde_json::json!({
            "version": setup.version,
            "library": setup.library,
            "prefix": setup.prefix,
            "host": setup.host.as_ref().map(|h| serde_json::json!({
                "command": h.command,
                "executable": h.executable,
                "version": [h.version.0, h.version.1],
            })),
            "host_note": setup.host_note,
            "site_folders_added": setup.added,
            "sys_path": setup.sys_path,
            "numpy": imports.numpy.as_ref().ok(),
            "numpy_error": imports.numpy.as_ref().err(),
            "rosbags": imports.rosbags.as_ref().ok().map(|(v, l)| serde_json::json!({"version": v, "location": l})),
            "rosbags_error": imports.rosbags.as_ref().err(),
            "rosbags_usable": usable,
            "fix": fix,
        });
        writeln!(out, "{json:#}")?;
        if let Some(fix) = fix {
            anyhow::bail!("rosbags is not usable from the embedded Python; fix: {fix}");
        }
        return Ok(());
    }
    let version = setup.version.split_whitespace().next().unwrap_or("?");
    writeln!(
        out,
        "embedded Python: {version} ({})",
        setup.version.replace('\n', " ")
    )?;
    writeln!(
        out,
        "  library: {}",
        setup
            .library
            .as_deref()
            .unwrap_or("(not found in /proc/self/maps)")
    )?;
    writeln!(out, "  prefix:  {}", setup.prefix)?;
    match &setup.host {
        Some(h) => writeln!(
            out,
            "python on PATH ({}): {} (Python {}.{})",
            h.command, h.executable, h.version.0, h.version.1
        )?,
        None => writeln!(out, "python on PATH: none")?,
    }
    if let Some(note) = &setup.host_note {
        writeln!(out, "  note: {note}")?;
    }
    if let Ok(venv) = std::env::var("VIRTUAL_ENV") {
        writeln!(out, "VIRTUAL_ENV: {venv}")?;
    }
    if setup.added.is_empty() {
        writeln!(out, "site folders added: none")?;
    } else {
        writeln!(out, "site folders added: {}", setup.added.join(", "))?;
    }
    writeln!(out, "sys.path:")?;
    for p in &setup.sys_path {
        writeln!(out, "  {p}")?;
    }
    let imports = python::imports().map_err(|e| anyhow::anyhow!("{e}"))?;
    match &imports.numpy {
        Ok(v) => writeln!(out, "numpy: {v}")?,
        Err(e) => writeln!(out, "numpy: not importable ({e})")?,
    }
    match (&imports.rosbags, &imports.numpy) {
        (Ok((version, location)), Ok(_)) => {
            writeln!(out, "rosbags: {version} from {location}: usable")?;
            Ok(())
        }
        (Ok(_), Err(e)) | (Err(e), _) => {
            let fix = python::fix_command(setup);
            writeln!(out, "rosbags: not usable ({e})")?;
            writeln!(out, "fix: {fix}")?;
            anyhow::bail!("rosbags is not usable from the embedded Python; fix: {fix}")
        }
    }
}

#[cfg(not(feature = "python"))]
pub fn run(_args: DoctorArgs) -> anyhow::Result<()> {
    // (--json prints the same two lines: there is nothing else to report.)
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "embedded Python: none (built with --no-default-features)"
    )?;
    writeln!(
        out,
        "native MCAP reading works; ROS1 .bag and ROS2 .db3 need the rosbags bridge"
    )?;
    anyhow::bail!(
        "rosbags is not usable: this build has no Python; fix: cargo build --release (default features include python)"
    )
}
