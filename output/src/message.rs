//! Message helpers every crate shares, so that a message stays short: a
//! list cut after a few items with a count of the rest, and plurals.

/// At most this many items of a list go into a message.
pub const LIST_MAX: usize = 10;

/// `items` joined with ", ", cut after `max` with "and N more".
///
/// ```
/// use mtdata_output::message::list;
/// assert_eq!(list(&["a", "b", "c"], 2), "a, b and 1 more");
/// assert_eq!(list(&["a", "b"], 2), "a, b");
/// ```
pub fn list<S: AsRef<str>>(items: &[S], max: usize) -> String {
    let shown: Vec<&str> = items.iter().take(max).map(AsRef::as_ref).collect();
    let more = items.len().saturating_sub(max);
    if more == 0 {
        shown.join(", ")
    } else {
        format!("{} and {more} more", shown.join(", "))
    }
}

/// `n thing` or `n things`.
///
/// ```
/// use mtdata_output::message::plural;
/// assert_eq!(plural(1, "sequence", "sequences"), "1 sequence");
/// assert_eq!(plural(0, "sequence", "sequences"), "0 sequences");
/// ```
pub fn plural(n: usize, one: &str, many: &str) -> String {
    if n == 1 {
        format!("{n} {one}")
    } else {
        format!("{n} {many}")
    }
}
