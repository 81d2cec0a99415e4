//! The controller's process: started without a shell in its own process group, its stdin
//! and stdout the protocol's two pipes, its stderr a file; never left running.
//!
//! On Linux the child is asked to die with the thread that started it
//! (`PR_SET_PDEATHSIG`), so even a SIGKILLed tracksim leaves no controller behind. At the
//! end of a run, on a fault, and when the run is dropped (Ctrl-C, a `check` cut short)
//! the whole group is killed and the child reaped, so nothing is left as a zombie either;
//! what the controller itself starts stays in its group and goes with it. What a SIGKILL
//! of tracksim does not reach is a grandchild (the signal is the direct child's): its
//! stdin is a pipe from tracksim that closes then, and a controller exits when it does.
//!
//! Both pipes have a thread of their own, so that neither side can block the other: a
//! controller that stops reading cannot stall tracksim on a full pipe (its reply is then
//! late, which is a fault), and one that floods its stdout is held by a bounded channel.

use std::io::{BufRead, BufReader, Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::mpsc::{channel, sync_channel, Receiver, RecvTimeoutError, Sender, TryRecvError};
use std::time::{Duration, Instant};

/// The longest line a controller may write, bytes: a reply is a few hundred.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// How much of a bad line a message shows, characters.
const SHOWN_OF_BAD_LINE: usize = 200;

/// What the controller said, or did not.
#[derive(Debug)]
pub enum Received {
    /// A whole line, without its newline.
    Line(String),
    /// Its stdout closed: it exited (or closed it).
    Closed,
    /// Nothing within the time given.
    TimedOut,
    /// Stopped before an answer came (Ctrl-C).
    Stopped,
    /// A line that is not UTF-8, too long, or a read that failed: why, and what of it
    /// could be read.
    Bad(String),
}

/// Where the controller's stderr goes.
pub enum StderrFile<'a> {
    /// A file the user's run names (beside its log): created or truncated.
    At(&'a Path),
    /// A fresh file in the temporary directory, never one that exists already.
    Temporary,
}

/// A running controller.
pub struct Child {
    process: std::process::Child,
    /// Lines to write to its stdin; dropped to close it.
    stdin: Option<Sender<String>>,
    lines: Receiver<Received>,
    stderr: PathBuf,
    /// Set once the child is reaped: its pid (and group id) may then be another's.
    reaped: Option<ExitStatus>,
}

impl Child {
    /// Starts `command` in `dir`, its stderr into `stderr`.
    pub fn spawn(command: &[String], dir: &Path, stderr: StderrFile<'_>) -> std::io::Result<Self> {
        let (program, args) = command
            .split_first()
            .ok_or_else(|| std::io::Error::other("no program to run"))?;
        let (err, stderr) = match stderr {
            StderrFile::At(path) => (std::fs::File::create(path)?, path.to_owned()),
            StderrFile::Temporary => temporary_file()?,
        };
        // A relative program with a slash (`./mine`) is the world's directory's, whatever
        // the platform does with a relative path and a current_dir.
        let program = if program.contains('/') && Path::new(program).is_relative() {
            dir.join(program)
        } else {
            PathBuf::from(program)
        };
        let mut cmd = Command::new(program);
        cmd.args(args)
            .current_dir(dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(err))
            // A Python controller that prints without flushing still answers at once.
            .env("PYTHONUNBUFFERED", "1")
            .env("TRACKSIM_CONTROLLER", "1");
        own_group_dying_with_parent(&mut cmd);
        let mut process = cmd.spawn()?;
        let (Some(stdin), Some(stdout)) = (process.stdin.take(), process.stdout.take()) else {
            let _ = process.kill();
            let _ = process.wait();
            return Err(std::io::Error::other("no pipes to the child"));
        };
        let (to_child, outgoing) = channel::<String>();
        std::thread::Builder::new()
            .name("tracksim-controller-writer".into())
            .spawn(move || write_lines(stdin, outgoing))?;
        // Two lines in flight at most: a controller that floods its stdout is held.
        let (send, lines) = sync_channel(2);
        std::thread::Builder::new()
            .name("tracksim-controller-reader".into())
            .spawn(move || read_lines(stdout, |r| send.send(r).is_ok()))?;
        Ok(Self {
            process,
            stdin: Some(to_child),
            lines,
            stderr,
            reaped: None,
        })
    }

    /// Queues one line (a newline added) for its stdin; it is written in order, without
    /// blocking the run.
    pub fn send(&mut self, line: &str) -> std::io::Result<()> {
        let stdin = self
            .stdin
            .as_ref()
            .ok_or_else(|| std::io::Error::other("stdin is closed"))?;
        stdin
            .send(format!("{line}\n"))
            .map_err(|_| std::io::Error::from(std::io::ErrorKind::BrokenPipe))
    }

    /// A line the controller wrote without being asked, if any (read before a step is
    /// sent: a reply must answer its own step).
    pub fn unasked(&mut self) -> Option<Received> {
        match self.lines.try_recv() {
            Ok(received) => Some(received),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Received::Closed),
        }
    }

    /// The next line, waiting at most `timeout`, and giving up early once `stop` is set.
    pub fn receive(&mut self, timeout: Duration, stop: impl Fn() -> bool) -> Received {
        const SLICE: Duration = Duration::from_millis(50);
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left.min(SLICE)) {
                Ok(received) => return received,
                Err(RecvTimeoutError::Disconnected) => return Received::Closed,
                Err(RecvTimeoutError::Timeout) if left <= SLICE => return Received::TimedOut,
                Err(RecvTimeoutError::Timeout) if stop() => return Received::Stopped,
                Err(RecvTimeoutError::Timeout) => {}
            }
        }
    }

    /// The file the controller's stderr goes to.
    pub fn stderr_path(&self) -> &Path {
        &self.stderr
    }

    /// The last `n` lines of the controller's stderr (of its last 64 KiB), for a message.
    pub fn last_stderr(&self, n: usize) -> Vec<String> {
        const TAIL: u64 = 64 << 10;
        let mut bytes = Vec::new();
        if let Ok(mut file) = std::fs::File::open(&self.stderr) {
            let len = file.metadata().map_or(0, |m| m.len());
            let _ = file.seek(std::io::SeekFrom::Start(len.saturating_sub(TAIL)));
            let _ = file.take(TAIL).read_to_end(&mut bytes);
        }
        let text = String::from_utf8_lossy(&bytes);
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(n)..]
            .iter()
            .map(|l| l.chars().take(SHOWN_OF_BAD_LINE).collect())
            .collect()
    }

    /// How the process ended, if it has: its group is killed (what it started goes with
    /// it) before it is reaped, while its pid cannot yet be another process's.
    pub fn exit_status(&mut self) -> Option<ExitStatus> {
        if self.reaped.is_none() && exited_unreaped(&self.process) {
            self.kill_group();
            self.reaped = self.process.wait().ok();
        }
        self.reaped
    }

    /// How the process ended, waiting up to `limit` for it to.
    pub fn wait_exit(&mut self, limit: Duration) -> Option<ExitStatus> {
        let step = Duration::from_millis(2);
        let deadline = Instant::now() + limit;
        loop {
            if let Some(status) = self.exit_status() {
                return Some(status);
            }
            if Instant::now() >= deadline {
                return None;
            }
            std::thread::sleep(step);
        }
    }

    /// Closes its stdin and waits up to `grace` for it to exit; then kills its group and
    /// reaps it. Returns whether it exited on its own.
    pub fn finish(&mut self, grace: Duration) -> bool {
        self.stdin = None;
        let exited = self.wait_exit(grace).is_some();
        self.kill_and_reap();
        exited
    }

    fn kill_and_reap(&mut self) {
        if self.reaped.is_none() {
            self.kill_group();
            self.reaped = self.process.wait().ok();
        }
    }

    /// Kills the controller's whole process group (what it started too). Only called
    /// while the child is not reaped, so the group id is still the child's.
    fn kill_group(&mut self) {
        #[cfg(unix)]
        {
            if let Ok(pid) = i32::try_from(self.process.id()) {
                // SAFETY: kill(2) with a negative pid signals the group the child leads
                // (it called setpgid(0, 0)); it touches no memory of ours.
                unsafe {
                    libc::kill(-pid, libc::SIGKILL);
                }
            }
        }
        let _ = self.process.kill();
    }
}

impl Drop for Child {
    fn drop(&mut self) {
        self.stdin = None;
        self.kill_and_reap();
    }
}

/// Whether the child has exited, without reaping it (its pid stays reserved).
fn exited_unreaped(process: &std::process::Child) -> bool {
    #[cfg(unix)]
    {
        let pid: libc::id_t = process.id();
        // SAFETY: waitid(2) writes only into `info`, a zeroed siginfo_t of ours; WNOWAIT
        // leaves the child waitable, so std's later wait() reaps it.
        unsafe {
            let mut info: libc::siginfo_t = std::mem::zeroed();
            let flags = libc::WEXITED | libc::WNOHANG | libc::WNOWAIT;
            libc::waitid(libc::P_PID, pid, &mut info, flags) == 0 && info.si_pid() != 0
        }
    }
    #[cfg(not(unix))]
    {
        let _ = process;
        false
    }
}

/// A new file in the temporary directory for a controller's stderr, created with
/// `create_new` (never one that exists, nor a link planted there).
fn temporary_file() -> std::io::Result<(std::fs::File, PathBuf)> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    for _ in 0..100 {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!(
            "tracksim-controller-{}-{nanos}-{n}.stderr",
            std::process::id()
        ));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(file) => return Ok((file, path)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other(
        "no fresh file for its stderr in the temporary directory",
    ))
}

/// Writes each queued line to the child's stdin until the queue closes (stdin then
/// closes) or the child stops reading (a broken pipe).
fn write_lines(stdin: std::process::ChildStdin, lines: Receiver<String>) {
    let mut stdin = std::io::BufWriter::new(stdin);
    for line in lines {
        if stdin
            .write_all(line.as_bytes())
            .and_then(|()| stdin.flush())
            .is_err()
        {
            return;
        }
    }
}

/// Reads lines of at most [`MAX_LINE_BYTES`] from `from`, handing each to `deliver` until
/// it refuses one, the stream ends, or a line is bad.
fn read_lines(from: impl Read, mut deliver: impl FnMut(Received) -> bool) {
    let mut reader = BufReader::new(from);
    loop {
        let mut line = Vec::new();
        let got = (&mut reader)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut line);
        let shown = |line: &[u8]| -> String {
            String::from_utf8_lossy(line)
                .chars()
                .take(SHOWN_OF_BAD_LINE)
                .collect()
        };
        let received = match got {
            Ok(0) => {
                deliver(Received::Closed);
                return;
            }
            Ok(_) if line.len() > MAX_LINE_BYTES => Received::Bad(format!(
                "a line longer than {MAX_LINE_BYTES} bytes, starting: {}",
                shown(&line)
            )),
            Ok(_) => {
                if line.last() == Some(&b'\n') {
                    line.pop();
                }
                if line.last() == Some(&b'\r') {
                    line.pop();
                }
                match String::from_utf8(line) {
                    Ok(text) => Received::Line(text),
                    Err(e) => Received::Bad(format!(
                        "a line that is not UTF-8 ({}): {}",
                        e.utf8_error(),
                        shown(e.as_bytes())
                    )),
                }
            }
            Err(e) => Received::Bad(format!("reading its stdout: {e}")),
        };
        let stop = matches!(received, Received::Bad(_));
        if !deliver(received) || stop {
            return;
        }
    }
}

/// The child leads a process group of its own, and on Linux is killed when the thread
/// that started it exits (also when tracksim is SIGKILLed).
fn own_group_dying_with_parent(cmd: &mut Command) {
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        #[cfg(target_os = "linux")]
        // SAFETY: getpid is async-signal-safe; called before the fork, in the parent.
        let parent = unsafe { libc::getpid() };
        // SAFETY: between fork and exec only async-signal-safe calls are made (setpgid,
        // prctl, getppid), nothing is allocated, and no memory of the parent is touched.
        unsafe {
            cmd.pre_exec(move || {
                if libc::setpgid(0, 0) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                #[cfg(target_os = "linux")]
                {
                    if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    // The parent may have died before prctl: then nothing would signal.
                    if libc::getppid() != parent {
                        return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
                    }
                }
                Ok(())
            });
        }
    }
}
