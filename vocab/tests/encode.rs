//! Encoding transcripts with the shipped Table III and small custom vocabularies.
#![allow(clippy::unwrap_used)]

use mtdata_vocab::{CommandProblem, Error, Vocab};

/// The shipped Table III with a "box" noun added, as a person would extend the file.
fn table3_with_box() -> Vocab {
    let text = include_str!("../../data/vocab/table3.toml");
    assert!(text.contains("\nspiky = 0.8\n"));
    let text = text.replace("\nspiky = 0.8\n", "\nspiky = 0.8\nbox = 0.9\n");
    Vocab::from_toml_str(&text, "table3-box.toml").unwrap()
}

/// What a failed encoding reported: problems, found verbs, found nouns,
/// unknown words with their suggestions, and the message.
type Failure = (
    Vec<CommandProblem>,
    Vec<String>,
    Vec<String>,
    Vec<(String, Vec<String>)>,
    String,
);

fn command_error(vocab: &Vocab, text: &str) -> Failure {
    match vocab.encode(text) {
        Err(err @ Error::Command { .. }) => {
            let message = err.to_string();
            let Error::Command {
                problems,
                found,
                unknown,
                ..
            } = err
            else {
                unreachable!()
            };
            let [(_, found_verbs), (_, found_nouns)] = <[_; 2]>::try_from(found).unwrap();
            let unknown = unknown
                .into_iter()
                .map(|u| (u.word, u.closest.iter().map(ToString::to_string).collect()))
                .collect();
            (problems, found_verbs, found_nouns, unknown, message)
        }
        other => panic!("expected a command error for {text:?}, got {other:?}"),
    }
}

#[test]
fn table3_values_match_the_paper() {
    let vocab = Vocab::table3();
    let verbs: Vec<(&str, f64)> = vocab
        .verbs()
        .iter()
        .map(|e| (e.phrase.as_str(), e.value))
        .collect();
    let nouns: Vec<(&str, f64)> = vocab
        .nouns()
        .iter()
        .map(|e| (e.phrase.as_str(), e.value))
        .collect();
    assert_eq!(
        verbs,
        [
            ("slide left", 0.0),
            ("slide right", 0.1),
            ("touch", 0.2),
            ("reach", 0.3),
            ("push", 0.4),
            ("pull", 0.5),
            ("point", 0.6),
            ("grasp", 0.7),
            ("lift", 0.8)
        ]
    );
    assert_eq!(
        nouns,
        [
            ("tractor", 0.0),
            ("hammer", 0.1),
            ("ball", 0.2),
            ("bus", 0.3),
            ("modi", 0.4),
            ("car", 0.5),
            ("cup", 0.6),
            ("cubes", 0.7),
            ("spiky", 0.8)
        ]
    );
    assert_eq!(vocab.name(), "table3");
    assert_eq!(vocab.source(), mtdata_vocab::TABLE3_SOURCE);
    assert_eq!(vocab.range(), 0.0..=1.0);
}

#[test]
fn every_entry_round_trips() {
    let vocab = Vocab::table3();
    let (verbs, nouns) = (vocab.verbs(), vocab.nouns());
    for (i, verb) in verbs.iter().enumerate() {
        // Pair each verb with a different noun so every noun is covered too.
        let noun = &nouns[i % nouns.len()];
        let enc = vocab
            .encode(&format!("{} the {}", verb.phrase, noun.phrase))
            .unwrap();
        assert_eq!(
            (enc.verb(), enc.values()[0]),
            (verb.phrase.as_str(), verb.value)
        );
        assert_eq!(
            (enc.noun(), enc.values()[1]),
            (noun.phrase.as_str(), noun.value)
        );
        assert!(enc.ignored.is_empty());
    }
}

#[test]
fn aliases_resolve_to_their_entry() {
    let vocab = Vocab::table3();
    let mut seen = 0;
    for (alias, kind, entry) in vocab.aliases() {
        let text = match kind {
            "verb" => format!("{alias} the ball"),
            _ => format!("lift the {alias}"),
        };
        let enc = vocab.encode(&text).unwrap();
        let got = match kind {
            "verb" => (enc.verb(), enc.values()[0]),
            _ => (enc.noun(), enc.values()[1]),
        };
        assert_eq!(got, (entry.phrase.as_str(), entry.value), "{text}");
        assert!(entry.aliases.iter().any(|a| a == alias));
        seen += 1;
    }
    assert!(seen >= 6);
    let enc = vocab.encode("Raise the cube").unwrap();
    assert_eq!((enc.verb(), enc.noun()), ("lift", "cubes"));
    assert_eq!(vocab.encode("grab cups").unwrap().noun(), "cup");
}

#[test]
fn punctuation_and_case_are_ignored() {
    let vocab = Vocab::table3();
    let enc = vocab.encode("Lift the ball.").unwrap();
    assert_eq!((enc.values()[0], enc.values()[1]), (0.8, 0.2));
    assert_eq!(enc, vocab.encode("lift the ball").unwrap());
    assert_eq!(enc, vocab.encode("LIFT,the;BALL!!").unwrap());
}

#[test]
fn multi_word_phrases_match_longest_first() {
    let vocab = Vocab::table3();
    let enc = vocab.encode("slide left the car").unwrap();
    assert_eq!((enc.verb(), enc.noun()), ("slide left", "car"));
    assert_eq!((enc.values()[0], enc.values()[1]), (0.0, 0.5));
    // "spiky ball" is an alias of spiky, so it must not also count as ball.
    assert_eq!(
        vocab.encode("touch the spiky ball").unwrap().noun(),
        "spiky"
    );

    let vocab = Vocab::from_toml_str(
        "name = \"t\"\n[verbs]\nslide = 0.1\n\"slide left\" = 0.2\n[nouns]\ncar = 0.5\nleft = 0.6\n",
        "slide.toml",
    )
    .unwrap();
    let enc = vocab.encode("Slide-left the car").unwrap();
    assert_eq!((enc.verb(), enc.values()[0]), ("slide left", 0.2));
    assert_eq!(vocab.encode("slide the car").unwrap().verb(), "slide");
}

#[test]
fn comma_separated_recorder_notes() {
    let vocab = table3_with_box();
    let enc = vocab.encode("front,blue,box,grasp").unwrap();
    assert_eq!((enc.verb(), enc.noun()), ("grasp", "box"));
    assert_eq!((enc.values()[0], enc.values()[1]), (0.7, 0.9));
    assert_eq!(enc.ignored, ["front", "blue"]);
}

#[test]
fn repeated_mention_counts_once() {
    let vocab = Vocab::table3();
    let enc = vocab.encode("lift lift the ball").unwrap();
    assert_eq!((enc.verb(), enc.noun()), ("lift", "ball"));
    // An alias and its entry are the same entry.
    assert_eq!(
        vocab
            .encode("raise, lift the balls and ball")
            .unwrap()
            .noun(),
        "ball"
    );
}

#[test]
fn zero_verbs() {
    let vocab = Vocab::table3();
    let (problems, verbs, nouns, unknown, message) = command_error(&vocab, "grap the ball");
    assert_eq!(problems, [CommandProblem::Missing("verb".into())]);
    assert!(verbs.is_empty());
    assert_eq!(nouns, ["ball"]);
    assert_eq!(unknown, [("grap".to_owned(), vec!["grasp".to_owned()])]);
    assert_eq!(
        message,
        r#"no verb in "grap the ball": found noun "ball"; unknown word "grap" (closest: grasp)"#
    );
}

#[test]
fn two_verbs() {
    let vocab = Vocab::table3();
    let (problems, verbs, nouns, unknown, message) =
        command_error(&vocab, "push and pul the ball, lift it");
    assert_eq!(problems, [CommandProblem::Several("verb".into())]);
    assert_eq!(verbs, ["push", "lift"]);
    assert_eq!(nouns, ["ball"]);
    assert_eq!(
        unknown[0],
        (
            "pul".to_owned(),
            vec!["pull".to_owned(), "push".to_owned(), "bus".to_owned()]
        )
    );
    assert_eq!(unknown[1].0, "it");
    assert_eq!(
        message,
        r#"more than one verb in "push and pul the ball, lift it": found verbs "push", "lift", noun "ball"; unknown words "pul" (closest: pull, push, bus), "it" (closest: none)"#
    );
}

#[test]
fn two_nouns() {
    let vocab = Vocab::table3();
    let (problems, verbs, nouns, unknown, message) =
        command_error(&vocab, "grasp the car and the rase cup");
    assert_eq!(problems, [CommandProblem::Several("noun".into())]);
    assert_eq!(verbs, ["grasp"]);
    assert_eq!(nouns, ["car", "cup"]);
    assert_eq!(
        unknown,
        [(
            "rase".to_owned(),
            vec!["raise (= lift)".to_owned(), "grasp".to_owned()]
        )]
    );
    assert_eq!(
        message,
        r#"more than one noun in "grasp the car and the rase cup": found verb "grasp", nouns "car", "cup"; unknown word "rase" (closest: raise (= lift), grasp)"#
    );
}

#[test]
fn nothing_known() {
    let vocab = Vocab::table3();
    let (problems, _, _, unknown, message) = command_error(&vocab, "Slide the thing");
    assert_eq!(
        problems,
        [
            CommandProblem::Missing("verb".into()),
            CommandProblem::Missing("noun".into())
        ]
    );
    assert_eq!(unknown[0].1, ["slide left", "slide right"]);
    assert!(message.starts_with(r#"no verb and no noun in "Slide the thing": found no verb or noun; unknown words "slide" (closest: slide left, slide right), "thing""#), "{message}");
    let (_, _, _, unknown, message) = command_error(&vocab, "");
    assert!(unknown.is_empty());
    assert_eq!(
        message,
        r#"no verb and no noun in "": found no verb or noun"#
    );
}

#[test]
fn strict_rejects_unknown_words() {
    let vocab = Vocab::table3();
    assert_eq!(
        vocab
            .encode_strict("Please lift the ball.")
            .unwrap()
            .ignored,
        Vec::<String>::new()
    );
    let relaxed = vocab.encode("lift the red ball").unwrap();
    assert_eq!(relaxed.ignored, ["red"]);
    let err = vocab.encode_strict("lift the red ball").unwrap_err();
    let Error::Command {
        problems, found, ..
    } = &err
    else {
        panic!("{err:?}")
    };
    assert_eq!(problems, &[CommandProblem::UnknownWords]);
    assert_eq!(
        found,
        &[
            ("verb".to_owned(), vec!["lift".to_owned()]),
            ("noun".to_owned(), vec!["ball".to_owned()])
        ]
    );
    assert_eq!(
        err.to_string(),
        r#"unknown word in "lift the red ball": found verb "lift", noun "ball"; unknown word "red" (closest: none)"#
    );
}

#[test]
fn lookup_normalises() {
    let vocab = Vocab::table3();
    assert_eq!(vocab.lookup("Slide  LEFT").unwrap().1.value, 0.0);
    assert_eq!(vocab.lookup("cube").unwrap().1.phrase, "cubes");
    assert!(vocab.lookup("slide").is_none());
}
