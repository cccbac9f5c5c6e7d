//! What the CLI says besides its results: the global `-q`/`-v` level,
//! progress bars that `-q` hides, and the `error:` / `warning:` / `note:`
//! prefixes, coloured as clap colours its own on a terminal only (anstream
//! strips the colour for pipes and files, and honours `NO_COLOR`).

use std::fmt::Display;
use std::sync::atomic::{AtomicU8, Ordering};

use anstyle::{AnsiColor, Style};

/// How much the CLI says on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// `-q`: errors, warnings and the results asked for only.
    Quiet = 0,
    /// The default: results, one line per input, progress on a terminal.
    Normal = 1,
    /// `-v`: every detail (per-stream notes, settings).
    Verbose = 2,
}

static LEVEL: AtomicU8 = AtomicU8::new(Level::Normal as u8);

/// Sets the level for the rest of the process (once, from the global flags).
pub fn set_level(level: Level) {
    LEVEL.store(level as u8, Ordering::Relaxed);
}

/// The level the global flags chose.
pub fn level() -> Level {
    match LEVEL.load(Ordering::Relaxed) {
        0 => Level::Quiet,
        1 => Level::Normal,
        _ => Level::Verbose,
    }
}

/// `-q` was given.
pub fn quiet() -> bool {
    level() == Level::Quiet
}

/// `-v` was given.
pub fn verbose() -> bool {
    level() == Level::Verbose
}

/// A progress bar of `len` steps with `template`; hidden under `-q` (and,
/// as indicatif does, when stderr is not a terminal).
pub fn bar(len: u64, template: &str) -> indicatif::ProgressBar {
    let bar = if quiet() {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(len)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// A spinner (work of unknown length); hidden under `-q`.
pub fn spinner() -> indicatif::ProgressBar {
    if quiet() {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new_spinner()
    }
}

const ERROR: Style = Style::new()
    .bold()
    .fg_color(Some(anstyle::Color::Ansi(AnsiColor::Red)));
const WARNING: Style = Style::new()
    .bold()
    .fg_color(Some(anstyle::Color::Ansi(AnsiColor::Yellow)));
const NOTE: Style = Style::new()
    .bold()
    .fg_color(Some(anstyle::Color::Ansi(AnsiColor::Cyan)));

/// `error: message` on stderr, whatever the level.
pub fn error(message: impl Display) {
    anstream::eprintln!("{ERROR}error:{ERROR:#} {message}");
}

/// `warning: message` on stderr, whatever the level: something was kept,
/// dropped or guessed that the user should know about.
pub fn warning(message: impl Display) {
    anstream::eprintln!("{WARNING}warning:{WARNING:#} {message}");
}

/// `note: message` on stderr, unless `-q`.
pub fn note(message: impl Display) {
    if !quiet() {
        anstream::eprintln!("{NOTE}note:{NOTE:#} {message}");
    }
}

/// A command's closing line on stdout (`wrote ...`), unless `-q`.
pub fn done(message: impl Display) {
    if !quiet() {
        println!("{message}");
    }
}

/// A line of progress on stderr (what a long command is doing), unless `-q`.
pub fn status(message: impl Display) {
    if !quiet() {
        eprintln!("{message}");
    }
}

/// `n thing` or `n things`: the one every crate's messages use.
pub use mtdata_output::message::plural;
