//! The records of every sacnav process: `tracing` to standard error (which the supervisor
//! keeps in `logs/NAME.log`), each tagged with the process's name and, for a collector, its
//! id; filtered by `RUST_LOG` (default [`DEFAULT_LOG_FILTER`]: sacnav's own from `info`, the
//! libraries' — wgpu, burn, zenoh, iceoryx2 — from `warn`, their `log` records included);
//! readable lines by default, JSON lines when `SACNAV_LOG_FORMAT=json` (the supervisor's
//! `--log-format json` sets it for the processes it starts).
//!
//! ```no_run
//! sacnav_shared::ProcessLog::new("collector").id(8).init().unwrap();
//! tracing::info!("publishing");
//! // 2026-12-22T04:32:45.075121Z  INFO collector id=8: publishing
//! ```

use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::str::FromStr;
use std::sync::Mutex;

use tracing::{Event, Subscriber};
use tracing_subscriber::EnvFilter;
use tracing_subscriber::fmt::format::{Format, Json, JsonFields, Writer};
use tracing_subscriber::fmt::time::{FormatTime, SystemTime};
use tracing_subscriber::fmt::writer::{BoxMakeWriter, MakeWriterExt};
use tracing_subscriber::fmt::{FmtContext, FormatEvent, FormatFields};
use tracing_subscriber::registry::LookupSpan;
use tracing_subscriber::util::SubscriberInitExt;

/// The filter when `RUST_LOG` is not set: every sacnav crate's records (their targets all
/// begin with `sacnav`) from `info`, the other libraries' from `warn`.
pub const DEFAULT_LOG_FILTER: &str = "warn,sacnav=info";

/// The environment variable that picks the records' form for a process: `text` or `json`.
pub const LOG_FORMAT_ENV: &str = "SACNAV_LOG_FORMAT";

/// The records' form.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum LogFormat {
    /// One readable line a record.
    #[default]
    Text,
    /// One JSON object a record.
    Json,
}

impl LogFormat {
    /// Its name (`text`, `json`), as [`LOG_FORMAT_ENV`] spells it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Text => "text",
            Self::Json => "json",
        }
    }
}

impl FromStr for LogFormat {
    type Err = LogInitError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "text" => Ok(Self::Text),
            "json" => Ok(Self::Json),
            other => Err(LogInitError::Format(other.to_string())),
        }
    }
}

/// Why the records cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum LogInitError {
    /// The log file cannot be opened.
    #[error("opening {path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// `RUST_LOG` is not a filter.
    #[error("RUST_LOG: {0}")]
    Filter(#[from] tracing_subscriber::filter::ParseError),
    /// `SACNAV_LOG_FORMAT` names no form.
    #[error("{LOG_FORMAT_ENV} must be text or json, got {0:?}")]
    Format(String),
    /// A subscriber was set already.
    #[error("records already go elsewhere: {0}")]
    Set(String),
}

/// How one process writes its records (see the module's docs).
#[derive(Debug, Clone)]
pub struct ProcessLog {
    process: String,
    id: Option<u64>,
    format: Option<LogFormat>,
    filter: Option<String>,
    file: Option<PathBuf>,
}

impl ProcessLog {
    /// The records of process `process` (`replay`, `learner`, `collector`, …).
    pub fn new(process: impl Into<String>) -> Self {
        Self {
            process: process.into(),
            id: None,
            format: None,
            filter: None,
            file: None,
        }
    }

    /// Tags every record with collector id `id` too.
    pub fn id(mut self, id: u64) -> Self {
        self.id = Some(id);
        self
    }

    /// Writes in `format` whatever [`LOG_FORMAT_ENV`] says.
    pub fn format(mut self, format: LogFormat) -> Self {
        self.format = Some(format);
        self
    }

    /// Filters with `spec` (a `RUST_LOG` directive list) whatever `RUST_LOG` says.
    pub fn filter(mut self, spec: &str) -> Self {
        self.filter = Some(spec.to_string());
        self
    }

    /// Appends every record to `file` as well as to standard error.
    pub fn also_to(mut self, file: &Path) -> Self {
        self.file = Some(file.to_path_buf());
        self
    }

    /// Sets up this process's records, then runs `body`: the exit status is 0 when it
    /// succeeds, and 1 when it returns an error, which goes out as an `error` record with its
    /// causes (`{:#}`). Records that cannot be set up (a bad `RUST_LOG`, say) are reported on
    /// standard error with exit status 2, before `body` runs.
    pub fn run<E: fmt::Display>(self, body: impl FnOnce() -> Result<(), E>) -> ExitCode {
        let process = self.process.clone();
        if let Err(e) = self.init() {
            eprintln!("{process}: {e}");
            return ExitCode::from(2);
        }
        match body() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                tracing::error!("{e:#}");
                ExitCode::FAILURE
            }
        }
    }

    /// Sets this process's subscriber (and passes the `log` crate's records to it).
    ///
    /// # Errors
    /// [`LogInitError`] when the file cannot be opened, `RUST_LOG` or `SACNAV_LOG_FORMAT`
    /// does not parse, or records already have a subscriber.
    pub fn init(self) -> Result<(), LogInitError> {
        let writer = match &self.file {
            None => BoxMakeWriter::new(std::io::stderr),
            Some(path) => {
                let file = std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(path)
                    .map_err(|source| LogInitError::Open {
                        path: path.clone(),
                        source,
                    })?;
                BoxMakeWriter::new(std::io::stderr.and(Mutex::new(file)))
            }
        };
        self.subscriber(writer)?
            .try_init()
            .map_err(|err| LogInitError::Set(err.to_string()))
    }

    /// The subscriber that writes this process's records to `writer`.
    ///
    /// # Errors
    /// [`LogInitError`] when `RUST_LOG` or `SACNAV_LOG_FORMAT` does not parse.
    pub fn subscriber(
        self,
        writer: BoxMakeWriter,
    ) -> Result<Box<dyn Subscriber + Send + Sync>, LogInitError> {
        let format = match self.format {
            Some(format) => format,
            None => match std::env::var(LOG_FORMAT_ENV) {
                Ok(name) if !name.is_empty() => name.parse()?,
                _ => LogFormat::Text,
            },
        };
        let spec = self
            .filter
            .or_else(|| std::env::var("RUST_LOG").ok().filter(|s| !s.is_empty()));
        let filter = match spec {
            Some(spec) => EnvFilter::try_new(spec)?,
            None => EnvFilter::new(DEFAULT_LOG_FILTER),
        };
        let tag = Tag {
            process: self.process,
            id: self.id,
        };
        let builder = tracing_subscriber::fmt()
            .with_env_filter(filter)
            .with_ansi(false)
            .with_writer(writer);
        Ok(match format {
            LogFormat::Text => Box::new(builder.event_format(TaggedText { tag }).finish()),
            LogFormat::Json => Box::new(
                builder
                    .json()
                    .event_format(TaggedJson {
                        tag,
                        inner: tracing_subscriber::fmt::format()
                            .json()
                            .with_span_list(true)
                            .with_current_span(false),
                    })
                    .finish(),
            ),
        })
    }
}

/// A process's name and collector id.
#[derive(Debug, Clone)]
struct Tag {
    process: String,
    id: Option<u64>,
}

impl fmt::Display for Tag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.id {
            Some(id) => write!(f, "{} id={id}", self.process),
            None => f.write_str(&self.process),
        }
    }
}

/// `TIME LEVEL PROCESS [id=N] [SPAN…]: FIELDS`, one line a record.
struct TaggedText {
    tag: Tag,
}

impl<S, N> FormatEvent<S, N> for TaggedText
where
    S: Subscriber + for<'a> LookupSpan<'a>,
    N: for<'a> FormatFields<'a> + 'static,
{
    fn format_event(
        &self,
        ctx: &FmtContext<'_, S, N>,
        mut writer: Writer<'_>,
        event: &Event<'_>,
    ) -> fmt::Result {
        SystemTime.format_time(&mut writer)?;
        write!(writer, " {:>5} {}", event.metadata().level(), self.tag)?;
        if let Some(scope) = ctx.event_scope() {
            for span in scope.from_root() {
                write!(writer, " {}", span.name())?;
            }
        }
        writer.write_str(": ")?;
        ctx.field_format().format_fields(writer.by_ref(), event)?;
        writeln!(writer)
    }
}

/// tracing's JSON record with `"process"` (and `"collector_id"`) first.
struct TaggedJson {
    tag: Tag,
    inner: Format<Json, SystemTime>,
}

impl<S> FormatEvent<S, JsonFields> for TaggedJson
where
    S: Subscriber + for<'a> LookupSpan<'a>,
{
    fn format_event(
        &self,
        ctx: &FmtContext<'_, S, JsonFields>,
        mut writer: Writer<'_>,
        event: &Event<'_>,
    ) -> fmt::Result {
        let mut record = String::new();
        self.inner
            .format_event(ctx, Writer::new(&mut record), event)?;
        let process = serde_json::to_string(&self.tag.process).map_err(|_| fmt::Error)?;
        let rest = record.strip_prefix('{').ok_or(fmt::Error)?;
        write!(writer, "{{\"process\":{process},")?;
        if let Some(id) = self.tag.id {
            write!(writer, "\"collector_id\":{id},")?;
        }
        writer.write_str(rest)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;

    /// A writer into a shared buffer.
    #[derive(Clone, Default)]
    struct Buffer(Arc<Mutex<Vec<u8>>>);

    impl std::io::Write for Buffer {
        fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(bytes);
            Ok(bytes.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// What `log` writes with `format` for collector 8, in a span.
    fn records(format: LogFormat) -> String {
        let buffer = Buffer::default();
        let out = buffer.clone();
        let subscriber = ProcessLog::new("collector")
            .id(8)
            .format(format)
            .filter(DEFAULT_LOG_FILTER)
            .subscriber(BoxMakeWriter::new(move || out.clone()))
            .unwrap();
        tracing::subscriber::with_default(subscriber, || {
            let _span = tracing::info_span!("learned").entered();
            tracing::info!(frames = 3, "publishing");
            tracing::debug!("not shown by default");
            tracing::warn!(target: "wgpu_core", "a library's warning");
            tracing::info!(target: "wgpu_core", "a library's info");
        });
        String::from_utf8(buffer.0.lock().unwrap().clone()).unwrap()
    }

    #[test]
    fn text_records_carry_the_process_its_id_and_its_spans() {
        let text = records(LogFormat::Text);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(
            lines[0].ends_with(" INFO collector id=8 learned: publishing frames=3"),
            "{text}"
        );
        assert!(
            lines[0].starts_with("20") && lines[0].contains('T'),
            "{text}"
        );
        assert!(
            lines[1].ends_with(" WARN collector id=8 learned: a library's warning"),
            "{text}"
        );
    }

    #[test]
    fn json_records_are_objects_with_the_process_and_id_first() {
        let text = records(LogFormat::Json);
        let records: Vec<serde_json::Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(records.len(), 2, "{text}");
        assert!(
            text.starts_with("{\"process\":\"collector\",\"collector_id\":8,"),
            "{text}"
        );
        assert_eq!(records[0]["level"], "INFO");
        assert_eq!(records[0]["fields"]["message"], "publishing");
        assert_eq!(records[0]["fields"]["frames"], 3);
        assert_eq!(records[0]["spans"][0]["name"], "learned");
        assert_eq!(records[1]["target"], "wgpu_core");
    }

    #[test]
    fn the_form_is_named_text_or_json() {
        assert_eq!("json".parse::<LogFormat>().unwrap(), LogFormat::Json);
        assert_eq!(
            LogFormat::Text.name().parse::<LogFormat>().unwrap(),
            LogFormat::Text
        );
        let err = "yaml".parse::<LogFormat>().unwrap_err().to_string();
        assert!(
            err.contains(LOG_FORMAT_ENV) && err.contains("yaml"),
            "{err}"
        );
    }
}
