//! The controller's process: started without a shell in its own process group, its stdin
//! and stdout the protocol's two pipes, its stderr a file; never left running.
//!
//! On Linux the child is asked to die with the thread that started it
//! (`PR_SET_PDEATHSIG`), so even a SIGKILLed tracksim leaves no controller behind; at the
//! end of a run, on a fault, and when the run is dropped (Ctrl-C, a `check` cut short)
//! the whole group is killed and reaped, so nothing is left as a zombie either. What the
//! controller itself starts stays in its group and goes with it, except what leaves it
//! (`setsid`), which only a SIGKILL of tracksim could leave running.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::time::Duration;

/// The longest line a controller may write, bytes: a reply is a few hundred.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// What the controller said, or did not.
#[derive(Debug)]
pub enum Received {
    /// A whole line, without its newline.
    Line(String),
    /// Its stdout closed: it exited (or closed it).
    Closed,
    /// Nothing within the time given.
    TimedOut,
    /// A line that is not UTF-8, too long, or a read that failed.
    Bad(String),
}

/// A running controller.
pub struct Child {
    process: std::process::Child,
    stdin: Option<std::io::BufWriter<ChildStdin>>,
    lines: Receiver<Received>,
    stderr: PathBuf,
}

impl Child {
    /// Starts `command` in `dir`, its stderr into the file `stderr` (created or truncated).
    pub fn spawn(command: &[String], dir: &Path, stderr: &Path) -> std::io::Result<Self> {
        let (program, args) = command
            .split_first()
            .ok_or_else(|| std::io::Error::other("no program to run"))?;
        let err = std::fs::File::create(stderr)?;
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
        let stdin = process.stdin.take().map(std::io::BufWriter::new);
        let stdout = process
            .stdout
            .take()
            .ok_or_else(|| std::io::Error::other("no stdout"))?;
        let (send, lines) = channel();
        std::thread::Builder::new()
            .name("tracksim-controller-reader".into())
            .spawn(move || read_lines(stdout, |r| send.send(r).is_ok()))?;
        Ok(Self {
            process,
            stdin,
            lines,
            stderr: stderr.to_owned(),
        })
    }

    /// Writes one line (a newline added) and flushes it.
    pub fn send(&mut self, line: &str) -> std::io::Result<()> {
        let stdin = self
            .stdin
            .as_mut()
            .ok_or_else(|| std::io::Error::other("stdin is closed"))?;
        stdin.write_all(line.as_bytes())?;
        stdin.write_all(b"\n")?;
        stdin.flush()
    }

    /// The next line, waiting at most `timeout`.
    pub fn receive(&mut self, timeout: Duration) -> Received {
        match self.lines.recv_timeout(timeout) {
            Ok(received) => received,
            Err(RecvTimeoutError::Timeout) => Received::TimedOut,
            Err(RecvTimeoutError::Disconnected) => Received::Closed,
        }
    }

    /// The file the controller's stderr goes to.
    pub fn stderr_path(&self) -> &Path {
        &self.stderr
    }

    /// The last `n` lines of the controller's stderr, for a message.
    pub fn last_stderr(&self, n: usize) -> Vec<String> {
        let text = std::fs::read(&self.stderr).unwrap_or_default();
        let text = String::from_utf8_lossy(&text);
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(n)..]
            .iter()
            .map(|l| l.chars().take(200).collect())
            .collect()
    }

    /// How the process ended, if it has.
    pub fn exit_status(&mut self) -> Option<std::process::ExitStatus> {
        self.process.try_wait().ok().flatten()
    }

    /// How the process ended, waiting up to `limit` for it to.
    pub fn wait_exit(&mut self, limit: Duration) -> Option<std::process::ExitStatus> {
        let step = Duration::from_millis(5);
        let mut waited = Duration::ZERO;
        loop {
            if let Some(status) = self.exit_status() {
                return Some(status);
            }
            if waited >= limit {
                return None;
            }
            std::thread::sleep(step);
            waited += step;
        }
    }

    /// Closes its stdin and waits up to `grace` for it to exit; then kills its group and
    /// reaps it. Returns whether it exited on its own.
    pub fn finish(&mut self, grace: Duration) -> bool {
        self.stdin = None;
        let exited = self.wait_exit(grace).is_some();
        self.kill_group();
        let _ = self.process.wait();
        exited
    }

    /// Kills the controller's whole process group (what it started too).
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
        self.kill_group();
        let _ = self.process.wait();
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
        let received = match got {
            Ok(0) => {
                deliver(Received::Closed);
                return;
            }
            Ok(_) if line.len() > MAX_LINE_BYTES => {
                Received::Bad(format!("a line longer than {MAX_LINE_BYTES} bytes"))
            }
            Ok(_) => {
                if line.last() == Some(&b'\n') {
                    line.pop();
                }
                if line.last() == Some(&b'\r') {
                    line.pop();
                }
                match String::from_utf8(line) {
                    Ok(text) => Received::Line(text),
                    Err(e) => Received::Bad(format!("not UTF-8: {e}")),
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
        // prctl, getppid), and no memory of the parent is touched.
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
                        return Err(std::io::Error::other("tracksim exited"));
                    }
                }
                Ok(())
            });
        }
    }
}
