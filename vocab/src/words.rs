//! Word splitting, phrase normalisation and edit distance.
//!
//! Vocabulary phrases and transcripts go through the same [`words`] function,
//! so anything a person can write in the file can also be matched in speech.

use crate::error::Suggestion;

/// Splits text into lowercase words.
///
/// Any character that is not a letter or digit separates words, because
/// recorders write commands as `front,blue,box,grasp` as often as with spaces.
/// Apostrophes are dropped instead, so "ball's" stays one word ("balls").
pub(crate) fn words(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current = String::new();
    for ch in text.chars() {
        if ch.is_alphanumeric() {
            current.extend(ch.to_lowercase());
        } else if is_apostrophe(ch) {
            continue;
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

fn is_apostrophe(ch: char) -> bool {
    matches!(ch, '\'' | '\u{2019}' | '\u{02BC}')
}

/// Normalises a phrase the way the vocabulary compares phrases: lowercase
/// words separated by single spaces, punctuation removed.
///
/// ```
/// assert_eq!(mtdata_vocab::normalize("  Slide\tLEFT! "), "slide left");
/// ```
pub fn normalize(phrase: &str) -> String {
    words(phrase).join(" ")
}

/// Largest edit distance at which a known phrase is still suggested.
const MAX_SUGGESTION_DISTANCE: usize = 2;

/// How many suggestions to show for one word.
const MAX_SUGGESTIONS: usize = 3;

/// Known phrases close to `word`, best first: at most three, within edit
/// distance two, one per entry.
///
/// `known` yields (phrase, entry) pairs in preference order (entries before
/// aliases), so on a tie the entry itself is shown rather than an alias.
/// A multi-word phrase also counts as close when one of its words is: a person
/// who says "slide" most likely meant "slide left" or "slide right", which are
/// too far away as whole strings. Words that are phrases of their own ("ball"
/// in "spiky ball") are skipped there, since the phrase itself is suggested.
///
/// A suggestion must also keep at least one character of the word: otherwise
/// every two-letter word ("it", "so") would be "close" to every short phrase.
pub(crate) fn closest<'a>(
    word: &str,
    known: impl IntoIterator<Item = (&'a str, &'a str)>,
) -> Vec<Suggestion> {
    let limit = MAX_SUGGESTION_DISTANCE.min(word.chars().count().saturating_sub(1));
    let known: Vec<(&str, &str)> = known.into_iter().collect();
    let is_phrase = |w: &str| known.iter().any(|(phrase, _)| *phrase == w);
    let mut scored: Vec<(usize, &str, &str)> = Vec::new();
    for &(phrase, entry) in &known {
        let whole = levenshtein(word, phrase);
        let part = phrase
            .split(' ')
            .filter(|w| *w != phrase && !is_phrase(w))
            .map(|w| levenshtein(word, w))
            .min()
            .unwrap_or(whole);
        let distance = whole.min(part);
        if distance > limit {
            continue;
        }
        match scored.iter_mut().find(|(_, _, e)| *e == entry) {
            Some(best) if distance < best.0 => *best = (distance, phrase, entry),
            Some(_) => {}
            None => scored.push((distance, phrase, entry)),
        }
    }
    // Stable, so equal distances keep the caller's preference order.
    scored.sort_by_key(|(distance, _, _)| *distance);
    scored
        .into_iter()
        .take(MAX_SUGGESTIONS)
        .map(|(_, phrase, entry)| Suggestion {
            phrase: phrase.to_owned(),
            entry: entry.to_owned(),
        })
        .collect()
}

/// Levenshtein distance over characters.
pub(crate) fn levenshtein(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    let mut current = vec![0; b.len() + 1];
    for (i, ca) in a.iter().enumerate() {
        current[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let substitute = previous[j] + usize::from(ca != cb);
            current[j + 1] = substitute.min(previous[j + 1] + 1).min(current[j] + 1);
        }
        std::mem::swap(&mut previous, &mut current);
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_on_any_punctuation() {
        assert_eq!(
            words("front,blue,box,grasp"),
            ["front", "blue", "box", "grasp"]
        );
        assert_eq!(words("Lift the ball."), ["lift", "the", "ball"]);
        assert_eq!(
            words("slide-left;\tthe  CAR!?"),
            ["slide", "left", "the", "car"]
        );
        assert!(words(" ,.;! ").is_empty());
    }

    #[test]
    fn apostrophes_join() {
        assert_eq!(words("the ball's"), ["the", "balls"]);
        assert_eq!(words("don\u{2019}t"), ["dont"]);
    }

    #[test]
    fn unicode_lowercase() {
        assert_eq!(normalize("ÉCRAN  Bleu"), "écran bleu");
    }

    #[test]
    fn edit_distance() {
        assert_eq!(levenshtein("grap", "grasp"), 1);
        assert_eq!(levenshtein("", "abc"), 3);
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(levenshtein("lift", "lift"), 0);
        assert_eq!(levenshtein("slideleft", "slide left"), 1);
    }

    #[test]
    fn closest_prefers_entries_and_dedupes() {
        let known = [
            ("grasp", "grasp"),
            ("lift", "lift"),
            ("grab", "grasp"),
            ("raise", "lift"),
        ];
        let found = closest("grap", known);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].to_string(), "grasp");
        let found = closest("rase", known);
        assert_eq!(found[0].to_string(), "raise (= lift)");
        assert!(closest("xylophone", known).is_empty());
        assert!(closest("it", [("lift", "lift")]).is_empty());
        assert_eq!(closest("lt", [("lift", "lift")]).len(), 0);
        assert_eq!(closest("lit", [("lift", "lift")]).len(), 1);
    }

    #[test]
    fn closest_matches_words_of_phrases() {
        let known = [
            ("slide left", "slide left"),
            ("slide right", "slide right"),
            ("lift", "lift"),
        ];
        let names: Vec<String> = closest("slide", known)
            .iter()
            .map(|c| c.to_string())
            .collect();
        assert_eq!(names, ["slide left", "slide right"]);
        let known = [
            ("ball", "ball"),
            ("spiky", "spiky"),
            ("spiky ball", "spiky"),
        ];
        let names: Vec<String> = closest("balll", known)
            .iter()
            .map(|c| c.to_string())
            .collect();
        assert_eq!(names, ["ball"]);
    }
}
