//! Encoders: how a parsed command becomes numbers for the network, and how
//! the network's numbers become words again.
//!
//! Two kinds sit behind the [`Encoder`] trait: the lookup table (the paper's
//! two numbers, one per word; one per slot for a vocab of named slots) and
//! word embeddings (the paper's planned word2vec step: the verb's vector,
//! then the noun's; with more slots, one vector per slot in slot order). Both parse transcripts
//! with the same [`Vocab`], so aliases, stopwords and multi-word phrases work
//! the same way; only the numbers differ.

use std::path::PathBuf;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::decode::{Decoding, Metric, SlotCandidates};
use crate::embed::{EmbeddingFormat, Embeddings};
use crate::error::{Error, Result};
use crate::{Encoding, Vocab};

/// Turns commands into values and values back into words.
pub trait Encoder: Send + Sync + std::fmt::Debug {
    /// The vocabulary that parses transcripts.
    fn vocab(&self) -> &Vocab;

    /// Values per word: 1 for the lookup table, the vector size for embeddings.
    fn dims_per_word(&self) -> usize;

    /// The values of a command parsed by this encoder's vocabulary: each
    /// slot's, in slot order (the verb's, then the noun's).
    fn values(&self, encoding: &Encoding) -> Result<Vec<f64>>;

    /// The nearest word of each slot to `values` (one part per slot).
    fn decode(&self, values: &[f64]) -> Result<Decoding>;

    /// A description that [`from_record`] turns back into this encoder,
    /// stored in dataset metadata so decoding needs no other file.
    fn record(&self) -> EncoderRecord;

    /// Total values per command.
    fn dims(&self) -> usize {
        self.vocab().slots().len() * self.dims_per_word()
    }

    /// Column suffixes: the slot names (`verb`, `noun`) for one value per
    /// word, else `verb.0` .. `verb.{k-1}`, `noun.0` .. `noun.{k-1}`.
    fn channel_names(&self) -> Vec<String> {
        let k = self.dims_per_word();
        let names = self.vocab().slot_names();
        if k == 1 {
            return names.into_iter().map(str::to_owned).collect();
        }
        names
            .iter()
            .flat_map(|word| (0..k).map(move |i| format!("{word}.{i}")))
            .collect()
    }

    /// Parses and encodes a transcript; `strict` makes unknown words errors.
    fn encode(&self, text: &str, strict: bool) -> Result<(Encoding, Vec<f64>)> {
        let encoding = if strict {
            self.vocab().encode_strict(text)?
        } else {
            self.vocab().encode(text)?
        };
        let values = self.values(&encoding)?;
        Ok((encoding, values))
    }
}

/// What encoder to use, as written on the command line:
/// `table3` (or `table`), `onehot`, `word2vec:PATH` (text or binary, detected) or
/// `glove:PATH`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EncoderChoice {
    /// The vocabulary's lookup table.
    Table,
    /// One channel per word of each slot (the widest slot sets the width of
    /// every part): a word's own value, shared with no other word, so that
    /// the slots' inputs combine without a hand-chosen scale.
    OneHot,
    /// A word2vec file, text or binary.
    Word2Vec(PathBuf),
    /// A GloVe text file.
    Glove(PathBuf),
}

impl FromStr for EncoderChoice {
    type Err = Error;

    fn from_str(s: &str) -> Result<EncoderChoice> {
        let bad = || Error::BadEncoder {
            found: s.to_owned(),
        };
        match s.split_once(':') {
            None if s == "table3" || s == "table" => Ok(EncoderChoice::Table),
            None if s == "onehot" || s == "one-hot" => Ok(EncoderChoice::OneHot),
            Some(("word2vec", path)) if !path.is_empty() => {
                Ok(EncoderChoice::Word2Vec(PathBuf::from(path)))
            }
            Some(("glove", path)) if !path.is_empty() => {
                Ok(EncoderChoice::Glove(PathBuf::from(path)))
            }
            _ => Err(bad()),
        }
    }
}

impl EncoderChoice {
    /// Builds the encoder; an embedding file is read keeping only the words
    /// the vocabulary's entries use.
    pub fn build(&self, vocab: Vocab) -> Result<Box<dyn Encoder>> {
        let (path, format) = match self {
            EncoderChoice::Table => return Ok(Box::new(TableEncoder { vocab })),
            EncoderChoice::OneHot => return Ok(Box::new(EmbeddingEncoder::one_hot(vocab)?)),
            EncoderChoice::Word2Vec(path) => {
                let format = EmbeddingFormat::detect_word2vec(&file_head(path)?);
                (path, format)
            }
            EncoderChoice::Glove(path) => (path, EmbeddingFormat::GloveText),
        };
        let wanted: Vec<String> = entry_words(&vocab).map(|(_, w)| w.to_owned()).collect();
        let keep = |word: &str| wanted.iter().any(|w| w == word);
        let embeddings = Embeddings::read(path, format, &keep)?;
        let encoder = EmbeddingEncoder::new(vocab, &embeddings, &path.display().to_string())?;
        Ok(Box::new(encoder))
    }
}

fn file_head(path: &std::path::Path) -> Result<Vec<u8>> {
    use std::io::Read;
    let io = |error| {
        Error::Embedding(crate::embed::EmbeddingError::Io {
            file: path.display().to_string(),
            error,
        })
    };
    let mut head = Vec::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(64 * 1024)
        .read_to_end(&mut head)
        .map_err(io)?;
    Ok(head)
}

/// Every (phrase, word) of the vocabulary's entries.
fn entry_words(vocab: &Vocab) -> impl Iterator<Item = (&str, &str)> {
    vocab
        .all_entries()
        .flat_map(|e| e.phrase.split(' ').map(move |w| (e.phrase.as_str(), w)))
}

/// The lookup table: one value per word, decoded by nearest value.
#[derive(Debug, Clone)]
pub struct TableEncoder {
    vocab: Vocab,
}

impl TableEncoder {
    /// Encodes with `vocab`'s values.
    pub fn new(vocab: Vocab) -> TableEncoder {
        TableEncoder { vocab }
    }
}

impl Encoder for TableEncoder {
    fn vocab(&self) -> &Vocab {
        &self.vocab
    }

    fn dims_per_word(&self) -> usize {
        1
    }

    fn values(&self, encoding: &Encoding) -> Result<Vec<f64>> {
        Ok(encoding.values())
    }

    fn decode(&self, values: &[f64]) -> Result<Decoding> {
        self.vocab.decode_values(values)
    }

    fn record(&self) -> EncoderRecord {
        EncoderRecord {
            kind: "table".to_owned(),
            source: self.vocab.source().to_owned(),
            dims_per_word: 1,
            ..EncoderRecord::default()
        }
    }
}

/// A serialisable description of an encoder, kept in dataset metadata.
/// For embeddings it holds every entry's vector, so a dataset can be decoded
/// without the (often multi-gigabyte) embedding file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EncoderRecord {
    /// `table`, `onehot`, `word2vec` or `glove`.
    pub kind: String,
    /// The vocabulary file (table) or embedding file it was built from.
    pub source: String,
    /// Values per word.
    pub dims_per_word: usize,
    /// Verb phrase and vector, in vocabulary order (empty for the table).
    pub verbs: Vec<(String, Vec<f64>)>,
    /// Noun phrase and vector, in vocabulary order (empty for the table).
    pub nouns: Vec<(String, Vec<f64>)>,
    /// The same for slots 2, 3, ... of a vocab of named slots (slot 0 is in
    /// `verbs`, slot 1 in `nouns`); absent for two slots.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub more_slots: Vec<Vec<(String, Vec<f64>)>>,
}

impl EncoderRecord {
    /// The stored (phrase, vector) pairs of slot `i`.
    fn slot(&self, i: usize) -> &[(String, Vec<f64>)] {
        match i {
            0 => &self.verbs,
            1 => &self.nouns,
            _ => self.more_slots.get(i - 2).map_or(&[], Vec::as_slice),
        }
    }

    /// Stores per-slot pairs in `verbs`, `nouns` and `more_slots`.
    fn set_slots(&mut self, mut slots: Vec<Vec<(String, Vec<f64>)>>) {
        let more = slots.split_off(slots.len().min(2));
        let mut two = slots.into_iter();
        self.verbs = two.next().unwrap_or_default();
        self.nouns = two.next().unwrap_or_default();
        self.more_slots = more;
    }
}

/// Rebuilds the encoder a [`Encoder::record`] describes, with `vocab`
/// parsing transcripts.
pub fn from_record(vocab: Vocab, record: &EncoderRecord) -> Result<Box<dyn Encoder>> {
    if record.kind == "table" {
        return Ok(Box::new(TableEncoder { vocab }));
    }
    let mut vectors = Vec::new();
    for (i, slot) in vocab.slots().iter().enumerate() {
        let stored = record.slot(i);
        let slot_vectors = slot
            .entries
            .iter()
            .map(|e| {
                stored
                    .iter()
                    .find(|(phrase, _)| *phrase == e.phrase)
                    .map(|(_, v)| v.clone())
                    .ok_or_else(|| Error::MissingWords {
                        source_file: record.source.clone(),
                        missing: vec![(e.phrase.clone(), e.phrase.clone())],
                    })
            })
            .collect::<Result<Vec<_>>>()?;
        vectors.push(slot_vectors);
    }
    let encoder = EmbeddingEncoder::from_vectors(vocab, record, vectors)?;
    Ok(Box::new(encoder))
}

/// Word vectors: one vector per slot (the verb's, then the noun's), a
/// multi-word phrase being the mean of its words; decoded by the
/// cosine-nearest entry of each slot.
#[derive(Debug, Clone)]
pub struct EmbeddingEncoder {
    vocab: Vocab,
    kind: String,
    source: String,
    dim: usize,
    /// Per slot, per entry (file order), its vector.
    vectors: Vec<Vec<Vec<f64>>>,
}

impl EmbeddingEncoder {
    /// Takes every entry's vector from `embeddings`; a word missing from the
    /// file is an error listing all missing words.
    pub fn new(vocab: Vocab, embeddings: &Embeddings, source: &str) -> Result<EmbeddingEncoder> {
        let mut missing = Vec::new();
        let mut vector = |phrase: &str| -> Vec<f64> {
            let mut sum = vec![0.0; embeddings.dim()];
            let words: Vec<&str> = phrase.split(' ').collect();
            for word in &words {
                match embeddings.get(word) {
                    Some(v) => sum.iter_mut().zip(v).for_each(|(s, x)| *s += f64::from(*x)),
                    None => missing.push((phrase.to_owned(), (*word).to_owned())),
                }
            }
            let n = words.len() as f64;
            sum.iter_mut().for_each(|s| *s /= n);
            sum
        };
        let vectors: Vec<Vec<Vec<f64>>> = vocab
            .slots()
            .iter()
            .map(|slot| slot.entries.iter().map(|e| vector(&e.phrase)).collect())
            .collect();
        if !missing.is_empty() {
            return Err(Error::MissingWords {
                source_file: source.to_owned(),
                missing,
            });
        }
        let kind = match embeddings.format() {
            EmbeddingFormat::GloveText => "glove",
            _ => "word2vec",
        };
        let record = EncoderRecord {
            kind: kind.to_owned(),
            source: source.to_owned(),
            dims_per_word: embeddings.dim(),
            ..EncoderRecord::default()
        };
        EmbeddingEncoder::from_vectors(vocab, &record, vectors)
    }

    /// One-hot vectors: word `i` of each slot is unit vector `i`, every part
    /// as wide as the largest slot; decoded by the nearest (cosine) word,
    /// which is the largest value of each part.
    pub fn one_hot(vocab: Vocab) -> Result<EmbeddingEncoder> {
        let dim = vocab
            .slots()
            .iter()
            .map(|s| s.entries.len())
            .max()
            .unwrap_or(1);
        let unit = |i: usize| (0..dim).map(|k| f64::from(u8::from(k == i))).collect();
        let vectors = vocab
            .slots()
            .iter()
            .map(|s| (0..s.entries.len()).map(unit).collect())
            .collect();
        let record = EncoderRecord {
            kind: "onehot".to_owned(),
            source: vocab.source().to_owned(),
            dims_per_word: dim,
            ..EncoderRecord::default()
        };
        EmbeddingEncoder::from_vectors(vocab, &record, vectors)
    }

    fn from_vectors(
        vocab: Vocab,
        record: &EncoderRecord,
        vectors: Vec<Vec<Vec<f64>>>,
    ) -> Result<EmbeddingEncoder> {
        let encoder = EmbeddingEncoder {
            vocab,
            kind: record.kind.clone(),
            source: record.source.clone(),
            dim: record.dims_per_word,
            vectors,
        };
        for slot in 0..encoder.vocab.slots().len() {
            encoder.check_distinct(slot)?;
        }
        Ok(encoder)
    }

    /// Cosine decoding needs every vector non-zero and no two entries of a
    /// slot pointing the same way.
    fn check_distinct(&self, slot: usize) -> Result<()> {
        let table = &self.vocab.slots()[slot];
        let vectors = &self.vectors[slot];
        let unusable = |phrase: &str, other: Option<String>| Error::UnusableVector {
            source_file: self.source.clone(),
            slot: table.name.clone(),
            phrase: phrase.to_owned(),
            other,
        };
        for (i, (entry, v)) in table.entries.iter().zip(vectors).enumerate() {
            if v.len() != self.dim || norm(v) == 0.0 || v.iter().any(|x| !x.is_finite()) {
                return Err(unusable(&entry.phrase, None));
            }
            for (other, w) in table.entries.iter().zip(vectors).take(i) {
                if cosine_distance(v, w) < 1e-9 {
                    return Err(unusable(&entry.phrase, Some(other.phrase.clone())));
                }
            }
        }
        Ok(())
    }
}

impl Encoder for EmbeddingEncoder {
    fn vocab(&self) -> &Vocab {
        &self.vocab
    }

    fn dims_per_word(&self) -> usize {
        self.dim
    }

    fn values(&self, encoding: &Encoding) -> Result<Vec<f64>> {
        let mut values = Vec::with_capacity(self.dims());
        for (k, slot) in self.vocab.slots().iter().enumerate() {
            let phrase = encoding.words.get(k).map_or("", |w| w.phrase.as_str());
            let vector = slot
                .entries
                .iter()
                .position(|e| e.phrase == phrase)
                .and_then(|i| self.vectors[k].get(i))
                .ok_or_else(|| Error::UnknownEntry {
                    slot: slot.name.clone(),
                    phrase: phrase.to_owned(),
                })?;
            values.extend_from_slice(vector);
        }
        Ok(values)
    }

    fn decode(&self, values: &[f64]) -> Result<Decoding> {
        if values.len() != self.dims() {
            return Err(Error::DecodeWidth {
                expected: self.dims(),
                found: values.len(),
            });
        }
        let parts: Vec<&[f64]> = values.chunks(self.dim).collect();
        for (slot, part) in self.vocab.slots().iter().zip(&parts) {
            if let Some(&value) = part.iter().find(|x| !x.is_finite()) {
                return Err(Error::NotFiniteOutput {
                    slot: slot.name.clone(),
                    value,
                });
            }
        }
        let slots = self
            .vocab
            .slots()
            .iter()
            .zip(&parts)
            .zip(&self.vectors)
            .map(|((slot, part), vectors)| SlotCandidates {
                slot: slot.name.clone(),
                candidates: Decoding::rank(
                    slot.entries
                        .iter()
                        .zip(vectors)
                        .map(|(e, v)| (e.phrase.as_str(), cosine_distance(part, v))),
                ),
            })
            .collect();
        Ok(Decoding {
            metric: Metric::Cosine,
            slots,
        })
    }

    fn record(&self) -> EncoderRecord {
        let slots = self
            .vocab
            .slots()
            .iter()
            .zip(&self.vectors)
            .map(|(slot, vectors)| {
                slot.entries
                    .iter()
                    .zip(vectors)
                    .map(|(e, v)| (e.phrase.clone(), v.clone()))
                    .collect()
            })
            .collect();
        let mut record = EncoderRecord {
            kind: self.kind.clone(),
            source: self.source.clone(),
            dims_per_word: self.dim,
            ..EncoderRecord::default()
        };
        record.set_slots(slots);
        record
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `1 - cos(a, b)`, clamped at 0 (rounding can make it -1e-16); an all-zero
/// output is as far as can be (distance 1).
fn cosine_distance(a: &[f64], b: &[f64]) -> f64 {
    let (na, nb) = (norm(a), norm(b));
    if na == 0.0 || nb == 0.0 {
        return 1.0;
    }
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    (1.0 - dot / (na * nb)).max(0.0)
}
