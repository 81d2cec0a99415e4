//! What recording can fail at. Its own file, at the bottom of `record/`: every part of the
//! recorder returns it (the sink, the profiles, the writer thread, the schedule), so it
//! may import none of them.

/// Everything the recorder can fail at: the file system, or MCAP encoding.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("writing the log: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("writing the log: {0}")]
    Io(#[from] std::io::Error),
    /// A message for a topic whose channel was not declared when the log was opened.
    #[error("writing the log: no channel was declared for {0}")]
    Undeclared(String),
}
