//! Progress of a long job on stderr. On a terminal it is indicatif's bar with
//! an ETA; anywhere else (a batch log, a pipe, `2> log`) a bar would print
//! nothing, so it is a plain line every [`LINE_INTERVAL`] or every tenth of
//! the work, whichever comes first (but not twice within [`MIN_GAP`], so a
//! short job does not fill the log), and one at the end:
//!
//! ```text
//! progress: 40% (spp 16/64), 12 s elapsed, ETA 18 s
//! ```

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The longest a batch log waits for a progress line.
pub(crate) const LINE_INTERVAL: Duration = Duration::from_secs(10);

/// The shortest time between two lines.
pub(crate) const MIN_GAP: Duration = Duration::from_secs(1);

/// Where progress goes: nowhere, a bar on a terminal, or lines.
pub(crate) struct Progress {
    bar: ProgressBar,
    lines: Option<Mutex<Lines>>,
}

/// When the last line was written and at which tenth of the work.
struct Lines {
    at: Instant,
    tenth: u64,
    /// The line at 100 % is written.
    done: bool,
}

impl Progress {
    /// Progress of `length` units of work on stderr, or none when `enabled`
    /// is false.
    pub fn new(enabled: bool, length: u64) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = if enabled && terminal {
            ProgressBar::with_draw_target(Some(length), ProgressDrawTarget::stderr())
        } else {
            // a hidden bar still keeps the position, the elapsed time and the ETA
            ProgressBar::hidden()
        };
        bar.set_length(length);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% {msg} ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        let lines = (enabled && !terminal).then(|| {
            Mutex::new(Lines {
                at: Instant::now(),
                tenth: 0,
                done: false,
            })
        });
        Self { bar, lines }
    }

    /// A short note shown beside the bar and in each line, e.g. `spp 16/64`.
    pub(crate) fn set_message(&self, message: String) {
        self.bar.set_message(message);
    }

    pub(crate) fn inc(&self, delta: u64) {
        self.bar.inc(delta);
        self.maybe_line();
    }

    pub(crate) fn set_position(&self, position: u64) {
        self.bar.set_position(position);
        self.maybe_line();
    }

    /// Clears the bar, or writes the last line.
    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
        if let Some(lines) = &self.lines {
            let mut l = lines.lock().unwrap_or_else(|e| e.into_inner());
            if !l.done {
                self.write_line();
                l.done = true;
            }
        }
    }

    fn maybe_line(&self) {
        let Some(lines) = &self.lines else { return };
        // workers that find the lock taken skip: someone is writing the line
        let Ok(mut l) = lines.try_lock() else { return };
        let tenth = (self.fraction() * 10.0).floor() as u64;
        let since = l.at.elapsed();
        if !l.done && (since >= LINE_INTERVAL || (tenth > l.tenth && since >= MIN_GAP)) {
            self.write_line();
            l.at = Instant::now();
            l.tenth = l.tenth.max(tenth);
            l.done = self.fraction() >= 1.0;
        }
    }

    fn fraction(&self) -> f64 {
        let len = self.bar.length().unwrap_or(0).max(1);
        (self.bar.position() as f64 / len as f64).clamp(0.0, 1.0)
    }

    fn write_line(&self) {
        let f = self.fraction();
        let elapsed = self.bar.elapsed();
        let message = self.bar.message();
        let note = if message.is_empty() {
            String::new()
        } else {
            format!(" ({message})")
        };
        let eta = if f > 0.0 && f < 1.0 {
            format!(", ETA {}", seconds(elapsed.as_secs_f64() * (1.0 - f) / f))
        } else {
            String::new()
        };
        eprintln!(
            "progress: {:.0}%{note}, {} elapsed{eta}",
            100.0 * f,
            seconds(elapsed.as_secs_f64())
        );
    }
}

/// `42 s`, `3 min 20 s`, `2 h 05 min`.
fn seconds(s: f64) -> String {
    let s = s.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, s / 60 % 60),
    }
}

#[cfg(test)]
mod tests {
    use super::seconds;

    #[test]
    fn durations_read_as_a_person_writes_them() {
        assert_eq!(seconds(0.2), "0 s");
        assert_eq!(seconds(59.4), "59 s");
        assert_eq!(seconds(200.0), "3 min 20 s");
        assert_eq!(seconds(7500.0), "2 h 05 min");
    }
}
