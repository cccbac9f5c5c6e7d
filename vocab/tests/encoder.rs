//! Encoders: every entry encodes and decodes back to itself (table and word
//! vectors), records rebuild the same encoder, and unusable embeddings are
//! refused with the entry named.
#![allow(clippy::unwrap_used)]

use std::io::Cursor;

use mtdata_vocab::embed::{EmbeddingFormat, Embeddings};
use mtdata_vocab::encoder::{EmbeddingEncoder, Encoder, TableEncoder, from_record};
use mtdata_vocab::{Error, Kind, Metric, Vocab};

/// Every way each entry can be said: its phrase and its aliases.
fn spellings(vocab: &Vocab, kind: Kind) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for entry in vocab.entries(kind) {
        out.push((entry.phrase.clone(), entry.phrase.clone()));
        for alias in &entry.aliases {
            out.push((alias.clone(), entry.phrase.clone()));
        }
    }
    out
}

fn round_trip_every_entry(encoder: &dyn Encoder) {
    let vocab = encoder.vocab();
    let mut checked = 0;
    for (verb_said, verb) in spellings(vocab, Kind::Verb) {
        for (noun_said, noun) in spellings(vocab, Kind::Noun) {
            let text = format!("please {verb_said} the {noun_said}");
            let (encoding, values) = encoder.encode(&text, true).unwrap();
            assert_eq!(
                (encoding.verb(), encoding.noun()),
                (verb.as_str(), noun.as_str()),
                "{text}"
            );
            assert_eq!(values.len(), encoder.dims());
            let decoded = encoder.decode(&values).unwrap();
            assert_eq!(decoded.words(), format!("{verb} {noun}"), "{text}");
            assert!(decoded.verb().distance.abs() < 1e-12, "{text}");
            assert!(decoded.noun().distance.abs() < 1e-12, "{text}");
            checked += 1;
        }
    }
    // Table III: 9 verbs + 6 aliases, 9 nouns + 8 aliases.
    assert_eq!(checked, 15 * 17);
}

#[test]
fn table_round_trips_every_entry_and_alias() {
    let encoder = TableEncoder::new(Vocab::table3());
    assert_eq!(encoder.channel_names(), ["verb", "noun"]);
    round_trip_every_entry(&encoder);
}

/// Word vectors, 3 dims, written as word2vec text: every Table III word
/// gets its own direction (a unit-ish vector from its index).
fn toy_embeddings(vocab: &Vocab) -> String {
    let mut words: Vec<&str> = Vec::new();
    for entry in vocab.verbs().iter().chain(vocab.nouns()) {
        for word in entry.phrase.split(' ') {
            if !words.contains(&word) {
                words.push(word);
            }
        }
    }
    let mut text = format!("{} 3\n", words.len());
    for (i, word) in words.iter().enumerate() {
        let a = i as f64 * 0.37;
        text.push_str(&format!(
            "{word} {:.6} {:.6} {:.6}\n",
            a.cos(),
            a.sin(),
            0.5 + 0.1 * i as f64
        ));
    }
    text
}

/// Reads word2vec text named `toy.txt`, keeping every word.
fn read_toy(text: String) -> Embeddings {
    let keep = |_: &str| true;
    Embeddings::from_reader(
        Cursor::new(text),
        EmbeddingFormat::Word2VecText,
        "toy.txt",
        &keep,
    )
    .unwrap()
}

fn toy_encoder() -> EmbeddingEncoder {
    let vocab = Vocab::table3();
    let text = toy_embeddings(&vocab);
    EmbeddingEncoder::new(vocab, &read_toy(text), "toy.txt").unwrap()
}

#[test]
fn embeddings_round_trip_every_entry_and_alias() {
    let encoder = toy_encoder();
    assert_eq!(encoder.dims(), 6);
    assert_eq!(
        encoder.channel_names(),
        ["verb.0", "verb.1", "verb.2", "noun.0", "noun.1", "noun.2"]
    );
    round_trip_every_entry(&encoder);
}

#[test]
fn a_phrase_is_the_mean_of_its_words() {
    let encoder = toy_encoder();
    let (_, values) = encoder.encode("slide left the car", true).unwrap();
    // slide is word 0 and left word 1 of the toy file.
    let (a0, a1) = (0.0f64, 0.37f64);
    let slide = [a0.cos(), a0.sin(), 0.5];
    let left = [a1.cos(), a1.sin(), 0.6];
    for i in 0..3 {
        let mean = (f64::from(slide[i] as f32) + f64::from(left[i] as f32)) / 2.0;
        assert!(
            (values[i] - mean).abs() < 1e-6,
            "{i}: {} vs {mean}",
            values[i]
        );
    }
}

#[test]
fn decoding_is_by_cosine_so_scale_does_not_matter() {
    let encoder = toy_encoder();
    let (_, values) = encoder.encode("push the cup", true).unwrap();
    let scaled: Vec<f64> = values.iter().map(|v| v * 0.25).collect();
    let decoded = encoder.decode(&scaled).unwrap();
    assert_eq!(decoded.metric, Metric::Cosine);
    assert_eq!(decoded.words(), "push cup");
    assert!(matches!(
        encoder.decode(&values[..5]),
        Err(Error::DecodeWidth {
            expected: 6,
            found: 5
        })
    ));
    let mut bad = values.clone();
    bad[4] = f64::NAN;
    assert!(matches!(
        encoder.decode(&bad),
        Err(Error::NotFiniteOutput { slot, .. }) if slot == "noun"
    ));
}

#[test]
fn a_record_rebuilds_the_same_encoder() {
    let encoder = toy_encoder();
    let record = encoder.record();
    let json = serde_json::to_string(&record).unwrap();
    let back = from_record(Vocab::table3(), &serde_json::from_str(&json).unwrap()).unwrap();
    for text in ["lift the ball", "slide right the spiky ball", "take cubes"] {
        assert_eq!(
            encoder.encode(text, true).unwrap(),
            back.encode(text, true).unwrap()
        );
    }
    let table = from_record(
        Vocab::table3(),
        &TableEncoder::new(Vocab::table3()).record(),
    )
    .unwrap();
    assert_eq!(table.dims(), 2);
}

#[test]
fn missing_words_are_all_named() {
    let vocab = Vocab::table3();
    let text = toy_embeddings(&vocab)
        .replace("\nmodi ", "\nmodo ")
        .replace("\nleft ", "\nlefty ");
    let err = EmbeddingEncoder::new(vocab, &read_toy(text), "toy.txt").unwrap_err();
    assert_eq!(
        err.to_string(),
        "toy.txt: no vector for \"left\" (in \"slide left\"), \"modi\"; add the words to the embedding file, or rename or remove those entries with `mtdata vocab rename`/`remove`"
    );
}

#[test]
fn two_entries_pointing_the_same_way_are_refused() {
    let vocab = Vocab::table3();
    let mut lines: Vec<String> = toy_embeddings(&vocab).lines().map(str::to_owned).collect();
    // Give "cup" twice the vector of "car": same direction.
    let car: Vec<f64> = lines
        .iter()
        .find(|l| l.starts_with("car "))
        .unwrap()
        .split(' ')
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    let cup = lines.iter().position(|l| l.starts_with("cup ")).unwrap();
    lines[cup] = format!("cup {} {} {}", 2.0 * car[0], 2.0 * car[1], 2.0 * car[2]);
    let text = lines.join("\n") + "\n";
    let err = EmbeddingEncoder::new(vocab, &read_toy(text), "toy.txt").unwrap_err();
    assert!(
        err.to_string()
            .contains("the noun \"cup\" has the same direction as the noun \"car\""),
        "{err}"
    );
}

#[test]
fn one_hot_gives_each_word_its_own_channel_and_survives_its_record() {
    let encoder: Box<dyn Encoder> = "onehot"
        .parse::<mtdata_vocab::encoder::EncoderChoice>()
        .unwrap()
        .build(Vocab::table3())
        .unwrap();
    // Table III: 9 verbs and 9 nouns, so 9 values per word.
    assert_eq!(encoder.dims_per_word(), 9);
    round_trip_every_entry(encoder.as_ref());
    let (_, values) = encoder.encode("push the ball", true).unwrap();
    assert_eq!(values.iter().filter(|&&v| v == 1.0).count(), 2);
    assert_eq!(values.iter().filter(|&&v| v == 0.0).count(), 16);
    let record = encoder.record();
    assert_eq!(record.kind, "onehot");
    let rebuilt = from_record(Vocab::table3(), &record).unwrap();
    assert_eq!(rebuilt.encode("push the ball", true).unwrap().1, values);
    // An output between two words decodes to the larger.
    let mut soft = values.clone();
    soft.iter_mut().for_each(|v| *v *= 0.6);
    soft[3] += 0.3;
    assert_eq!(rebuilt.decode(&soft).unwrap().words(), "push ball");
}
