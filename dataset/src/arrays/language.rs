//! Descriptions in array datasets: one-hot token rows (a paired dataset's
//! language files) decoded to sentences, with the token names from a
//! `vocabulary.txt` (line k names token k) or, without one, `wk`.

use std::path::{Path, PathBuf};

use mtdata_ingest::array::{TextArray, TextOptions};

use crate::error::{Error, Result};

/// A sequence's description: its sentences (the first is the canonical
/// one, the others its synonyms), each a list of words.
#[derive(Debug, Clone, PartialEq)]
pub struct Description {
    /// The sentences, in file order.
    pub sentences: Vec<Vec<String>>,
    /// Where it was read (a file, or `descriptions.txt line 4`), for messages.
    pub origin: String,
}

impl Description {
    /// The canonical sentence as text: its words joined by spaces.
    pub fn text(&self) -> String {
        self.sentences
            .first()
            .map(|s| s.join(" "))
            .unwrap_or_default()
    }
}

/// Token names: `vocabulary.txt`'s lines, or `wk` for token k.
#[derive(Debug, Clone)]
pub struct TokenNames {
    /// The names, when a vocabulary file gives them.
    names: Option<Vec<String>>,
    /// The file they came from.
    file: Option<PathBuf>,
}

impl TokenNames {
    /// Reads `path` when given (it must exist), else `default` when it exists.
    pub fn load(path: Option<&Path>, default: &Path) -> Result<TokenNames> {
        let file = match path {
            Some(p) => Some(p.to_path_buf()),
            None => default.is_file().then(|| default.to_path_buf()),
        };
        let Some(file) = file else {
            return Ok(TokenNames {
                names: None,
                file: None,
            });
        };
        let text = std::fs::read_to_string(&file).map_err(|error| Error::Io {
            path: file.clone(),
            error,
        })?;
        let names: Vec<String> = text.lines().map(|l| l.trim().to_lowercase()).collect();
        if let Some(k) = names.iter().position(|n| n.contains(char::is_whitespace)) {
            return Err(Error::Arrays {
                path: file,
                at: Some(format!("line {}", k + 1)),
                problem: format!(
                    "token `{}` has a space in it; a vocabulary file names one word per line",
                    names[k]
                ),
            });
        }
        Ok(TokenNames {
            names: Some(names),
            file: Some(file),
        })
    }

    /// The name of token `index`, or why there is none.
    fn name(&self, index: usize) -> std::result::Result<String, String> {
        match &self.names {
            None => Ok(format!("w{index}")),
            Some(names) => match names.get(index) {
                Some(n) if !n.is_empty() => Ok(n.clone()),
                Some(_) => Err(format!(
                    "token {index} is an empty line of the vocabulary {}",
                    self.file_name()
                )),
                None => Err(format!(
                    "token index {index} is past the vocabulary's {} words ({}); the language files and the vocabulary do not match",
                    names.len(),
                    self.file_name()
                )),
            },
        }
    }

    fn file_name(&self) -> String {
        self.file
            .as_deref()
            .map_or_else(String::new, |f| f.display().to_string())
    }
}

/// A language file's tokens: the hot index of each row. A row must hold
/// one 1 and zeros elsewhere; a row that does not is named by its line
/// (the file is read again for it, on that error only).
pub fn tokens(path: &Path, array: &TextArray) -> Result<Vec<usize>> {
    let mut tokens = Vec::with_capacity(array.rows);
    for (r, row) in array.values.chunks(array.cols.max(1)).enumerate() {
        let hot: Vec<usize> = row
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(i, _)| i)
            .collect();
        let problem = match hot.as_slice() {
            [i] if row[*i] == 1.0 => {
                tokens.push(*i);
                continue;
            }
            [] => "a one-hot row with no hot entry (all zeros)".to_owned(),
            [i] => format!("a one-hot row whose entry {i} is {}, not 1", row[*i]),
            many => format!(
                "a one-hot row with {} hot entries (columns {}); each row is one token",
                many.len(),
                many.iter()
                    .map(|i| (i + 1).to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        return Err(Error::Arrays {
            path: path.to_path_buf(),
            at: Some(format!(
                "line {}",
                row_line(&std::fs::read(path).unwrap_or_default(), r)
            )),
            problem,
        });
    }
    Ok(tokens)
}

/// The 1-based line of data row `row` (blank and `#` lines are not rows).
fn row_line(bytes: &[u8], row: usize) -> usize {
    let options = TextOptions::default();
    let mut seen = 0;
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let text = line.split(|&b| b == options.comment).next().unwrap_or(&[]);
        if text.iter().all(|b| b.is_ascii_whitespace()) {
            continue;
        }
        if seen == row {
            return i + 1;
        }
        seen += 1;
    }
    seen + 1
}

/// The begin/end token: `given`, or the token that opens and closes every
/// file. `files` are each file's path and tokens.
pub fn begin_end(files: &[(PathBuf, Vec<usize>)], given: Option<usize>) -> Result<usize> {
    if let Some(token) = given {
        return Ok(token);
    }
    let Some((first_path, first)) = files.first() else {
        return Ok(0);
    };
    let opens = first.first().copied();
    let Some(token) = opens.filter(|t| first.last() == Some(t)) else {
        return Err(Error::Arrays {
            path: first_path.clone(),
            at: None,
            problem: format!(
                "the first language file does not open and close with one token (it opens with {} and closes with {}), so the begin/end token cannot be found; give `bos_eos = INDEX` in the layout's [arrays] table",
                show(opens),
                show(first.last().copied())
            ),
        });
    };
    for (path, tokens) in files {
        if tokens.first() != Some(&token) || tokens.last() != Some(&token) {
            return Err(Error::Arrays {
                path: path.clone(),
                at: None,
                problem: format!(
                    "token {token} opens and closes the other language files, but this one opens with {} and closes with {}; give `bos_eos = INDEX` in the layout's [arrays] table if another token frames the sentences",
                    show(tokens.first().copied()),
                    show(tokens.last().copied())
                ),
            });
        }
    }
    Ok(token)
}

fn show(token: Option<usize>) -> String {
    token.map_or_else(|| "nothing".to_owned(), |t| format!("token {t}"))
}

/// The sentences of one language file: its tokens split at the begin/end
/// token (`T a b c T T d e f T` and `T a b c T d e f T` alike), each word
/// named by `names`.
pub fn sentences(
    path: &Path,
    tokens: &[usize],
    begin_end: usize,
    names: &TokenNames,
) -> Result<Description> {
    let mut sentences = Vec::new();
    for piece in tokens.split(|t| *t == begin_end) {
        if piece.is_empty() {
            continue;
        }
        let words = piece
            .iter()
            .map(|&t| names.name(t))
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|problem| Error::Arrays {
                path: path.to_path_buf(),
                at: None,
                problem,
            })?;
        sentences.push(words);
    }
    if sentences.is_empty() {
        return Err(Error::Arrays {
            path: path.to_path_buf(),
            at: None,
            problem: format!("the file holds no sentence (only the begin/end token {begin_end})"),
        });
    }
    Ok(Description {
        sentences,
        origin: path.display().to_string(),
    })
}
