//! What recording can fail at. Its own file, at the bottom of `record/`: every part of the
//! recorder returns these (the table of topics, the sink, the profiles, the writer
//! thread, the schedule), so it may import none of them.

/// Everything the recorder can fail at: the file system, or MCAP encoding.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The MCAP writer failed.
    #[error("writing the log: {0}")]
    Mcap(#[from] mcap::McapError),
    /// Writing the file failed.
    #[error("writing the log: {0}")]
    Io(#[from] std::io::Error),
    /// A message for a topic whose channel was not declared when the log was opened.
    #[error("writing the log: no channel was declared for {0}")]
    Undeclared(String),
    /// JSON telemetry for a topic not declared as JSON.
    #[error("writing the log: {0} is not a JSON topic")]
    NotJson(String),
    /// A message for a JSON topic declared at run time did not serialise to JSON.
    #[error("writing the log: {0}")]
    Json(#[from] serde_json::Error),
    /// A topic that cannot be declared (a sensor whose topic another has).
    #[error("opening the log: {0}")]
    Topic(#[from] TopicError),
}

/// Why a topic cannot be declared.
#[derive(Debug, thiserror::Error)]
pub enum TopicError {
    /// The name does not start with `/`.
    #[error("topic `{0}`: a topic's name starts with `/`")]
    NotAbsolute(String),
    /// The name is taken: a topic of either profile has it.
    #[error("topic `{0}` is declared already")]
    Taken(String),
    /// A probe's period that is neither every To nor every so many seconds.
    #[error("topic `{0}`: a probe is written every To or every so many seconds")]
    Period(String),
}
