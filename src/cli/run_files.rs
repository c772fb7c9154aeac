//! A run's line-per-record output files (metrics.jsonl, episodes.csv): written as the run goes,
//! marked by each checkpoint (how many bytes and lines had reached the disk), and cut back to
//! the mark when the run resumes (`checkpointing.rs`).

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use walker_lab::algo::{EpisodeRecord, IterationMetrics};

/// How far one output file had got at the checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FileMark {
    /// Its name in the run's directory.
    pub name: String,
    pub bytes: u64,
    pub lines: u64,
}

/// A run's line-per-record output files — metrics.jsonl, episodes.csv, either may be off —
/// which a checkpoint marks and a resume cuts back to the mark.
pub struct RunFiles {
    dir: PathBuf,
    metrics: Option<Output>,
    episodes: Option<Output>,
    /// Also print each iteration's metrics on stdout (`--json`).
    pub echo: bool,
}

struct Output {
    name: &'static str,
    file: BufWriter<File>,
    bytes: u64,
    lines: u64,
}

impl Output {
    fn create(dir: &Path, name: &'static str, header: Option<&str>) -> Result<Self, String> {
        let path = dir.join(name);
        let file = File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut out = Self { name, file: BufWriter::new(file), bytes: 0, lines: 0 };
        if let Some(h) = header {
            out.line(h)?;
        }
        Ok(out)
    }

    /// Opens the file for appending after cutting it back to `mark`, checking that its first
    /// `mark.bytes` bytes hold `mark.lines` lines.
    fn resume(dir: &Path, name: &'static str, mark: &FileMark) -> Result<Self, String> {
        let path = dir.join(name);
        let io = |e: std::io::Error| format!("{}: {e}", path.display());
        let mut file = OpenOptions::new().read(true).write(true).open(&path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        if len < mark.bytes {
            return Err(format!(
                "{}: {len} bytes, shorter than the {} its checkpoint says were written",
                path.display(),
                mark.bytes
            ));
        }
        let mut head = Vec::new();
        (&mut file).take(mark.bytes).read_to_end(&mut head).map_err(io)?;
        let lines = head.iter().filter(|&&b| b == b'\n').count() as u64;
        if lines != mark.lines || head.last().is_some_and(|&b| b != b'\n') {
            return Err(format!(
                "{}: its first {} bytes hold {lines} lines, not the {} its checkpoint says (changed since?)",
                path.display(),
                mark.bytes,
                mark.lines
            ));
        }
        file.set_len(mark.bytes).map_err(io)?;
        file.seek(SeekFrom::End(0)).map_err(io)?;
        Ok(Self { name, file: BufWriter::new(file), bytes: mark.bytes, lines: mark.lines })
    }

    fn line(&mut self, text: &str) -> Result<(), String> {
        writeln!(self.file, "{text}").map_err(|e| format!("writing {}: {e}", self.name))?;
        self.bytes += text.len() as u64 + 1;
        self.lines += 1;
        Ok(())
    }

    fn mark(&mut self) -> Result<FileMark, String> {
        self.file.flush().map_err(|e| format!("writing {}: {e}", self.name))?;
        // The lines reach the disk before the checkpoint that counts them.
        self.file.get_ref().sync_data().map_err(|e| format!("writing {}: {e}", self.name))?;
        Ok(FileMark { name: self.name.into(), bytes: self.bytes, lines: self.lines })
    }
}

pub const METRICS: &str = "metrics.jsonl";
pub const EPISODES: &str = "episodes.csv";

impl RunFiles {
    /// New files in `dir`: metrics.jsonl if `metrics`, episodes.csv (with its header) if
    /// `episodes`.
    pub fn create(dir: &Path, metrics: bool, episodes: bool) -> Result<Self, String> {
        Ok(Self {
            dir: dir.to_path_buf(),
            metrics: metrics.then(|| Output::create(dir, METRICS, None)).transpose()?,
            episodes: episodes.then(|| Output::create(dir, EPISODES, Some(EpisodeRecord::CSV_HEADER))).transpose()?,
            echo: false,
        })
    }

    /// The files a checkpoint marked, cut back to their marks, to append to.
    pub fn resume(dir: &Path, marks: &[FileMark]) -> Result<Self, String> {
        let mut files = Self { dir: dir.to_path_buf(), metrics: None, episodes: None, echo: false };
        for mark in marks {
            match mark.name.as_str() {
                METRICS => files.metrics = Some(Output::resume(dir, METRICS, mark)?),
                EPISODES => files.episodes = Some(Output::resume(dir, EPISODES, mark)?),
                other => return Err(format!("{}: the checkpoint marks an unknown file {other:?}", dir.display())),
            }
        }
        Ok(files)
    }

    pub fn iteration(&mut self, m: &IterationMetrics) -> Result<(), String> {
        let line = serde_json::to_string(m).expect("json");
        if self.echo {
            println!("{line}");
        }
        self.metrics.as_mut().map_or(Ok(()), |f| f.line(&line))
    }

    pub fn episode(&mut self, e: &EpisodeRecord) -> Result<(), String> {
        self.episodes.as_mut().map_or(Ok(()), |f| f.line(&e.csv_row()))
    }

    /// Flushes every file to disk and says how far each has got.
    pub fn marks(&mut self) -> Result<Vec<FileMark>, String> {
        self.metrics.iter_mut().chain(self.episodes.iter_mut()).map(Output::mark).collect()
    }

    /// Flushes (at the end of a run).
    pub fn flush(&mut self) -> Result<(), String> {
        self.marks().map(|_| ()).map_err(|e| format!("{}: {e}", self.dir.display()))
    }
}
