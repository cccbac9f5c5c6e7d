//! A dataset file's metadata: one typed struct, [`Meta`], and the only
//! place its `mtdata.*` keys (the Parquet footer's key-value pairs) are
//! spelled. [`Meta::from_pairs`] reads the footer, [`Meta::to_pairs`] writes
//! it; both go through serde, so a field and its key are named once.
//!
//! The footer holds strings only. Text fields are stored as they are,
//! numbers in Rust's shortest round-trip form, and structured fields as
//! JSON. Keys this version does not know are kept in [`Meta::other`], so a
//! file written by a newer mtdata loses nothing when rewritten.

use std::collections::BTreeMap;

use mtdata_vocab::encoder::{Encoder, EncoderRecord};
use serde::{Deserialize, Serialize};

/// What a dataset file says about itself. Every field is optional: files
/// from `import lerobot`, `eval`, `generate` and `activity` carry only the
/// fields that hold for their rows.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// The mtdata version that wrote the file.
    #[serde(
        rename = "mtdata.version",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub version: Option<String>,
    /// The layout's TOML text.
    #[serde(
        rename = "mtdata.layout",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub layout: Option<String>,
    /// The layout's name.
    #[serde(
        rename = "mtdata.layout_name",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub layout_name: Option<String>,
    /// The sequences' fixed rate, Hz.
    #[serde(
        rename = "mtdata.rate_hz",
        default,
        skip_serializing_if = "Option::is_none",
        with = "number"
    )]
    pub rate_hz: Option<f64>,
    /// The command encoder's kind (`table`, `word2vec`, `glove`).
    #[serde(
        rename = "mtdata.encoder",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub encoder: Option<String>,
    /// The command encoder's record: enough to rebuild it and decode.
    #[serde(
        rename = "mtdata.encoder_record",
        default,
        skip_serializing_if = "Option::is_none",
        with = "json"
    )]
    pub encoder_record: Option<EncoderRecord>,
    /// The command columns, in order.
    #[serde(
        rename = "mtdata.command_columns",
        default,
        skip_serializing_if = "Option::is_none",
        with = "json"
    )]
    pub command_columns: Option<Vec<String>>,
    /// The vocab's TOML text.
    #[serde(
        rename = "mtdata.vocab",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub vocab: Option<String>,
    /// Where the vocab came from (a file, or `<shipped table3>`).
    #[serde(
        rename = "mtdata.vocab_source",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub vocab_source: Option<String>,
    /// The recordings ingested, each with its counts.
    #[serde(
        rename = "mtdata.sources",
        default,
        skip_serializing_if = "Option::is_none",
        with = "json"
    )]
    pub sources: Option<serde_json::Value>,
    /// The synthetic set the file was generated as (`case1`).
    #[serde(
        rename = "mtdata.synth",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub synth: Option<String>,
    /// What a LeRobot import came from.
    #[serde(
        rename = "mtdata.lerobot",
        default,
        skip_serializing_if = "Option::is_none",
        with = "json"
    )]
    pub lerobot: Option<serde_json::Value>,
    /// What `mtdata eval` predicted.
    #[serde(
        rename = "mtdata.predictions",
        default,
        skip_serializing_if = "Option::is_none",
        with = "json"
    )]
    pub predictions: Option<serde_json::Value>,
    /// What `mtdata generate` generated.
    #[serde(
        rename = "mtdata.generated",
        default,
        skip_serializing_if = "Option::is_none",
        with = "json"
    )]
    pub generated: Option<serde_json::Value>,
    /// What `mtdata activity` computed.
    #[serde(
        rename = "mtdata.activity",
        default,
        skip_serializing_if = "Option::is_none",
        with = "json"
    )]
    pub activity: Option<serde_json::Value>,
    /// Keys this version does not know (other tools', or a newer mtdata's),
    /// kept as they were.
    #[serde(flatten)]
    pub other: BTreeMap<String, String>,
}

/// A footer value that does not parse as its field's type.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("metadata `{key}`: {problem}")]
pub struct MetaError {
    /// The footer key.
    pub key: String,
    /// What is wrong with its value.
    pub problem: String,
}

impl Meta {
    /// Metadata that says only which mtdata version wrote the file.
    pub fn new() -> Self {
        Meta {
            version: Some(crate::VERSION.to_owned()),
            ..Meta::default()
        }
    }

    /// Reads the footer's key-value pairs. A later duplicate key wins, as
    /// in a map.
    pub fn from_pairs<K: AsRef<str>, V: AsRef<str>>(
        pairs: impl IntoIterator<Item = (K, V)>,
    ) -> Result<Meta, MetaError> {
        let map: serde_json::Map<String, serde_json::Value> = pairs
            .into_iter()
            .map(|(k, v)| (k.as_ref().to_owned(), v.as_ref().to_owned().into()))
            .collect();
        let parse = |map| serde_json::from_value::<Meta>(serde_json::Value::Object(map));
        parse(map.clone()).map_err(|error| {
            // serde's message does not name the field: find the pair that fails alone.
            let key = map
                .iter()
                .find(|(k, v)| parse([((*k).clone(), (*v).clone())].into_iter().collect()).is_err())
                .map_or_else(String::new, |(k, _)| k.clone());
            MetaError {
                key,
                problem: error.to_string(),
            }
        })
    }

    /// The footer's key-value pairs, known keys first in field order.
    pub fn to_pairs(&self) -> Vec<(String, String)> {
        let Ok(serde_json::Value::Object(map)) = serde_json::to_value(self) else {
            // Every field serialises to a string; nothing else can come out.
            return Vec::new();
        };
        map.into_iter()
            .filter_map(|(k, v)| match v {
                serde_json::Value::String(s) => Some((k, s)),
                _ => None,
            })
            .collect()
    }

    /// Records the command encoding: the encoder's kind and record, the
    /// command columns and the vocab with its source.
    pub fn set_commands(&mut self, encoder: &dyn Encoder, columns: Vec<String>) {
        let record = encoder.record();
        let vocab = encoder.vocab();
        self.encoder = Some(record.kind.clone());
        self.encoder_record = Some(record);
        self.command_columns = Some(columns);
        self.vocab = Some(vocab.to_toml_string());
        self.vocab_source = Some(vocab.source().to_owned());
    }

    /// The fields a derived file (predictions, a generated sequence) keeps
    /// from its source: what describes its rows and channels. `commands`
    /// also keeps the encoder, command columns and vocab, for files whose
    /// command channels still hold the source's encoding.
    pub fn carried_over(&self, commands: bool) -> Meta {
        let mut meta = Meta {
            rate_hz: self.rate_hz,
            layout: self.layout.clone(),
            layout_name: self.layout_name.clone(),
            synth: self.synth.clone(),
            ..Meta::new()
        };
        if commands {
            meta.encoder = self.encoder.clone();
            meta.encoder_record = self.encoder_record.clone();
            meta.command_columns = self.command_columns.clone();
            meta.vocab = self.vocab.clone();
            meta.vocab_source = self.vocab_source.clone();
        }
        meta
    }

    /// The metadata as JSON with typed values (numbers, lists, objects;
    /// keys without the `mtdata.` prefix), for `--json` output and Python.
    pub fn to_json(&self) -> serde_json::Value {
        let mut out = serde_json::Map::new();
        let mut put = |key: &str, value: serde_json::Value| {
            out.insert(key.to_owned(), value);
        };
        let text = |v: &Option<String>| v.clone().map(serde_json::Value::String);
        let fields = [
            ("version", text(&self.version)),
            ("layout", text(&self.layout)),
            ("layout_name", text(&self.layout_name)),
            ("rate_hz", self.rate_hz.map(serde_json::Value::from)),
            ("encoder", text(&self.encoder)),
            (
                "encoder_record",
                self.encoder_record
                    .as_ref()
                    .and_then(|r| serde_json::to_value(r).ok()),
            ),
            (
                "command_columns",
                self.command_columns.clone().map(serde_json::Value::from),
            ),
            ("vocab", text(&self.vocab)),
            ("vocab_source", text(&self.vocab_source)),
            ("sources", self.sources.clone()),
            ("synth", text(&self.synth)),
            ("lerobot", self.lerobot.clone()),
            ("predictions", self.predictions.clone()),
            ("generated", self.generated.clone()),
            ("activity", self.activity.clone()),
        ];
        for (key, value) in fields {
            if let Some(value) = value {
                put(key, value);
            }
        }
        for (key, value) in &self.other {
            put(key, value.clone().into());
        }
        serde_json::Value::Object(out)
    }
}

/// A number stored as its shortest round-trip text.
mod number {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};

    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => s.serialize_str(&v.to_string()),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        let text = String::deserialize(d)?;
        text.trim()
            .parse()
            .map(Some)
            .map_err(|_| D::Error::custom(format!("value {text:?} is not a number")))
    }
}

/// A structured value stored as JSON text.
mod json {
    use serde::{
        Deserialize, Deserializer, Serialize, Serializer, de::DeserializeOwned, de::Error,
    };

    pub fn serialize<T: Serialize, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(v) => {
                s.serialize_str(&serde_json::to_string(v).map_err(serde::ser::Error::custom)?)
            }
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, T: DeserializeOwned, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        let text = String::deserialize(d)?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| D::Error::custom(format!("value is not the JSON expected ({e})")))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn pairs_round_trip_and_keep_unknown_keys() {
        let meta = Meta {
            rate_hz: Some(12.5),
            layout_name: Some("icub43".into()),
            command_columns: Some(vec!["command.verb".into(), "command.noun".into()]),
            other: BTreeMap::from([("pandas".to_owned(), "{}".to_owned())]),
            ..Meta::new()
        };
        let pairs = meta.to_pairs();
        assert!(pairs.contains(&("mtdata.rate_hz".into(), "12.5".into())));
        assert!(pairs.contains(&(
            "mtdata.command_columns".into(),
            r#"["command.verb","command.noun"]"#.into()
        )));
        assert_eq!(Meta::from_pairs(pairs).unwrap(), meta);
    }

    #[test]
    fn a_bad_value_names_its_key() {
        let err = Meta::from_pairs([("mtdata.rate_hz", "fast")]).unwrap_err();
        assert!(err.to_string().contains("not a number"), "{err}");
        assert_eq!(err.key, "mtdata.rate_hz");
        let err = Meta::from_pairs([("mtdata.command_columns", "[1")]).unwrap_err();
        assert!(err.to_string().contains("JSON"), "{err}");
    }
}
