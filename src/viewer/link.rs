//! The link to the terminal: when the next frame may be written, and how good it may be.
//!
//! Over SSH the local tty never fills: sshd takes every byte at once into its channel
//! window and the network buffers, so megabytes of old frames can queue between the
//! viewer and the user's screen. The only honest signal is the terminal's own: after
//! each frame the viewer asks for a device status report (`ESC [ 5 n`), which every
//! VT100-compatible terminal answers (`ESC [ 0 n`) once it has read everything written
//! before the question. A frame is written only while at most one is unanswered, so at
//! most two are ever on the way: the link stays busy and never queues.
//!
//! The answers also measure the link. Each frame is written between two questions, and
//! the terminal answers each once it has read everything before it: the first answer
//! comes when the frame before has been shown, the second when this one has, so the time
//! between the two is this frame's time on the link, whatever the round trip and whether
//! the link was idle or busy: R = Σb / Σ(a₂ − a₁) over recent frames. A question written
//! while nothing is on the way is answered after one round trip (plus the terminal's
//! reading): the least of those seen recently is the rtt.
//!
//! From the rate comes the quality: a frame should arrive within the frame interval, so
//! it may have R × interval bytes. The viewer plans the frame at its current rung of the
//! [`LADDER`], one rung better when there may be room, and steps down until it fits;
//! only when the last rung does not fit does the frame rate drop, by itself, as frames
//! wait for answers.
//!
//! A terminal that has not answered the first question within a second is taken not to
//! answer: frames are then paced by the local tty's output queue and by writes that
//! block, as before. An answer that comes after all turns answer pacing back on.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// The question: a device status report.
pub const QUESTION: &[u8] = b"\x1b[5n";

/// How long the first answer may take before the terminal is taken not to answer.
const FIRST_ANSWER_WAIT: Duration = Duration::from_secs(1);

/// A question unanswered this long is written off (the answer was lost, say to a
/// shell while the viewer was suspended), so that a lost answer cannot stop the viewer.
const WRITE_OFF: Duration = Duration::from_secs(3);

/// The longest the viewer waits, when it quits, for the answers still owed. Waiting costs
/// the user nothing they can see: the bytes that give the screen back travel behind the
/// frames on their way, and the answers come right after those; an answer not waited
/// for reaches the shell as typed text.
pub const QUIT_WAIT: Duration = Duration::from_secs(2);

/// The rate assumed for the answers owed before the link has been measured: a slow one,
/// so that a quit soon after the first frame still waits for its answer.
const UNMEASURED_RATE: f64 = 8_000.0;

/// Frames written while this many are unanswered wait.
const MAX_UNANSWERED: usize = 2;

/// How many recent frames the rate is measured over.
const WINDOW: usize = 12;

/// With `--max-rate`, how much of a pause may be made up for by bytes written at once:
/// over seconds, the bytes a second stay within a few percent of the cap.
const MAX_RATE_CREDIT: Duration = Duration::from_millis(100);

/// A frame may use this share of what the link carries in a frame interval.
const HEADROOM: f64 = 0.9;

/// The rungs of the quality ladder: how far, per channel, a moving frame may stray from
/// the exact one (the colours already set are reused within it; see `Quality::reuse`).
///
/// Measured in `benches/ladder.rs` on the spinning cube, teapot and spot: reuse gives
/// the most bytes for the least error at every error level (tolerance alone, fewer
/// levels per channel and the 256-colour palette all cost more bytes for the same
/// error). Colours within one level already halve the bytes of a smooth-shaded frame;
/// each rung after takes a quarter to a third off, so that a frame can use most of
/// what the link carries.
pub const LADDER: [u8; 11] = [0, 1, 2, 3, 4, 6, 8, 12, 16, 24, 32];

/// How frames are paced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pacing {
    /// The first question is on its way.
    Probing,
    /// By the terminal's answers.
    Answers,
    /// The terminal did not answer: by the local tty's output queue and blocking writes.
    Local,
}

/// What the link allows now.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gate {
    /// A frame may be written.
    Open,
    /// Not before an answer comes, or until then at the latest, whichever is first.
    Answer(Option<Instant>),
    /// Not before then (`--max-rate`).
    Until(Instant),
}

/// A frame's time on the link: the answers before and after it.
#[derive(Clone, Copy, Debug)]
struct Sample {
    bytes: usize,
    /// Seconds between the two answers.
    secs: f64,
    /// When its last answer came.
    at: Instant,
}

/// Two answers this close: the link went from one frame to the next without a pause.
const BUSY_GAP: Duration = Duration::from_millis(2);

/// The rate measured on a busy link holds this long after the last such frame...
const BUSY_FRESH: Duration = Duration::from_secs(2);

/// ... and then frames may have this much more, until they fill the link again.
const PROBE_GROWTH: f64 = 1.25;

/// One question on its way.
#[derive(Clone, Copy, Debug)]
struct Asked {
    at: Instant,
    /// Before a frame (`None`), or after a frame of this many bytes.
    after: Option<usize>,
    /// Whether nothing else was on the way when it was written.
    idle: bool,
}

/// The pacing state and the link's measured rate and round trip.
#[derive(Debug)]
pub struct Link {
    pacing: Pacing,
    /// Questions unanswered, oldest first.
    asked: VecDeque<Asked>,
    /// When the first question was asked, while probing.
    probe: Option<Instant>,
    /// When the answer to the question before the frame on its way now came, and
    /// whether the link was busy then (see [`Link::busy`]).
    lead: Option<(Instant, bool)>,
    /// When the last answer after a frame came.
    last_end: Option<Instant>,
    /// Recent frames.
    samples: VecDeque<Sample>,
    /// Recent frames that found the link busy, however long ago: the link was still
    /// carrying the frame before when this one began (the answer before it came right
    /// after the answer after that one), so their time is their own at the link's rate;
    /// after a pause, a link that allows a burst may carry the start of a frame at once.
    busy: VecDeque<Sample>,
    /// Recent round trips of questions written on an idle link, in seconds.
    trips: VecDeque<f64>,
    /// `--max-rate`, bytes a second.
    max_rate: Option<f64>,
    /// With `--max-rate`: when the bytes written so far have been carried.
    free_at: Option<Instant>,
}

impl Link {
    /// A link not yet asked anything, capped at `max_rate` bytes a second when given.
    pub fn new(max_rate: Option<u64>) -> Self {
        Link {
            pacing: Pacing::Probing,
            asked: VecDeque::new(),
            probe: None,
            lead: None,
            last_end: None,
            samples: VecDeque::new(),
            busy: VecDeque::new(),
            trips: VecDeque::new(),
            max_rate: max_rate.map(|r| r.max(1) as f64),
            free_at: None,
        }
    }

    /// How frames are paced now.
    pub fn pacing(&self) -> Pacing {
        self.pacing
    }

    /// Whether frames are written between questions.
    pub fn asking(&self) -> bool {
        self.pacing != Pacing::Local
    }

    /// Questions unanswered.
    pub fn owed(&self) -> usize {
        self.asked.len()
    }

    /// Frames whose answer has not come.
    fn frames_owed(&self) -> usize {
        self.asked.iter().filter(|q| q.after.is_some()).count()
    }

    /// A frame of `bytes` was written at `now`: between two questions when
    /// [`Link::asking`] (`lead`: whether the question before it was written too; the
    /// question alone, at the start, is a frame of no bytes without one).
    pub fn wrote(&mut self, now: Instant, bytes: usize, lead: bool) {
        if let Some(rate) = self.max_rate {
            // A token bucket: time the link stood idle counts, up to a little, so that
            // the time spent rendering the frame the link waited for is not lost.
            let idle_from = now.checked_sub(MAX_RATE_CREDIT).unwrap_or(now);
            let from = self.free_at.map_or(now, |t| t.max(idle_from));
            self.free_at = Some(from + Duration::from_secs_f64(bytes as f64 / rate));
        }
        if !self.asking() {
            return;
        }
        self.probe.get_or_insert(now);
        let idle = self.asked.is_empty();
        if lead {
            self.asked.push_back(Asked {
                at: now,
                after: None,
                idle,
            });
        }
        self.asked.push_back(Asked {
            at: now,
            after: Some(bytes),
            idle: idle && !lead,
        });
    }

    /// An answer came at `at`: everything before the oldest question has been shown.
    pub fn answer(&mut self, at: Instant) {
        if self.pacing != Pacing::Answers {
            // The first answer, or a late one after the fallback: the terminal answers.
            self.pacing = Pacing::Answers;
            self.probe = None;
        }
        let Some(q) = self.asked.pop_front() else {
            return; // one we had written off
        };
        if q.idle {
            push_window(
                &mut self.trips,
                at.saturating_duration_since(q.at).as_secs_f64(),
            );
        }
        match (q.after, self.lead.take()) {
            (None, _) => {
                let busy = self
                    .last_end
                    .is_some_and(|e| at.saturating_duration_since(e) < BUSY_GAP);
                self.lead = Some((at, busy));
            }
            (Some(bytes), Some((lead, busy))) => {
                self.last_end = Some(at);
                // At least a tenth of a millisecond, so that a tiny frame on a fast link
                // does not claim an endless rate.
                let secs = at.saturating_duration_since(lead).as_secs_f64().max(1e-4);
                let sample = Sample { bytes, secs, at };
                push_window(&mut self.samples, sample);
                if busy {
                    push_window(&mut self.busy, sample);
                }
            }
            (Some(_), None) => self.last_end = Some(at),
        }
    }

    /// Gives up waiting for answers that should have come by `now`: the first one
    /// (the terminal does not answer), or very old ones (lost).
    pub fn tick(&mut self, now: Instant) {
        if self.pacing == Pacing::Probing
            && self
                .probe
                .is_some_and(|t| now.saturating_duration_since(t) >= FIRST_ANSWER_WAIT)
        {
            self.pacing = Pacing::Local;
            self.asked.clear();
        }
        while self
            .asked
            .front()
            .is_some_and(|q| now.saturating_duration_since(q.at) >= WRITE_OFF)
        {
            self.asked.pop_front();
            self.lead = None;
        }
    }

    /// Forgets the questions on their way (after a suspend, when a shell may have read
    /// their answers).
    pub fn forget(&mut self) {
        self.asked.clear();
        self.lead = None;
        self.last_end = None;
        if self.pacing == Pacing::Probing {
            self.probe = None;
        }
    }

    /// Whether a frame may be written at `now`.
    pub fn gate(&self, now: Instant) -> Gate {
        if self.asking() && self.frames_owed() >= MAX_UNANSWERED {
            let deadline = match (self.pacing, self.probe, self.asked.front()) {
                (Pacing::Probing, Some(t), _) => Some(t + FIRST_ANSWER_WAIT),
                (_, _, Some(q)) => Some(q.at + WRITE_OFF),
                _ => None,
            };
            return Gate::Answer(deadline);
        }
        match self.free_at {
            Some(t) if t > now => Gate::Until(t),
            _ => Gate::Open,
        }
    }

    /// How long from `now` the answers owed should take to come: the bytes on their way
    /// at the measured rate (a slow link's before there is one), a round trip and a
    /// margin; at most [`QUIT_WAIT`], and while the terminal has not answered yet, no
    /// longer than its first answer may take.
    pub fn answers_due(&self, now: Instant) -> Duration {
        let bytes: usize = self.asked.iter().filter_map(|q| q.after).sum();
        let carry = bytes as f64 / self.rate().unwrap_or(UNMEASURED_RATE);
        let secs = carry + self.rtt().unwrap_or(0.1) + 0.05;
        let due = Duration::from_secs_f64(secs).min(QUIT_WAIT);
        match (self.pacing, self.probe) {
            (Pacing::Probing, Some(t)) => {
                due.min((t + FIRST_ANSWER_WAIT).saturating_duration_since(now))
            }
            _ => due,
        }
    }

    /// The bytes the link carries a second: measured, and never above `--max-rate`.
    pub fn rate(&self) -> Option<f64> {
        let ratio = |w: &VecDeque<Sample>| {
            let (bytes, secs) = w
                .iter()
                .fold((0usize, 0.0f64), |(b, t), s| (b + s.bytes, t + s.secs));
            (secs > 0.0).then(|| bytes as f64 / secs)
        };
        // The frames that found the link busy tell its rate; the others may have gone
        // faster than it carries for long (a shaper's burst after a pause). Without
        // busy frames for a while (the frames are smaller than the link could carry),
        // a little more is allowed, so that frames can grow until they fill it again.
        let measured = match (ratio(&self.busy), ratio(&self.samples)) {
            (Some(busy), Some(all)) => {
                let fresh = match (self.busy.back(), self.samples.back()) {
                    (Some(b), Some(s)) => s.at.saturating_duration_since(b.at) < BUSY_FRESH,
                    _ => false,
                };
                Some(if fresh {
                    busy
                } else {
                    all.min(busy * PROBE_GROWTH)
                })
            }
            (busy, all) => busy.or(all),
        };
        match (measured, self.max_rate) {
            (Some(m), Some(cap)) => Some(m.min(cap)),
            (m, cap) => m.or(cap),
        }
    }

    /// The round trip, seconds: the least seen recently on an idle link.
    pub fn rtt(&self) -> Option<f64> {
        self.trips.iter().copied().reduce(f64::min)
    }

    /// The most bytes a frame may have to reach the screen within `interval`, when the
    /// link's rate is known.
    pub fn budget(&self, interval: Duration) -> Option<usize> {
        self.rate()
            .map(|r| (r * interval.as_secs_f64() * HEADROOM) as usize)
    }

    /// What the status line says of the link.
    pub fn describe(&self) -> String {
        match (self.pacing, self.rate()) {
            (Pacing::Local, _) if self.max_rate.is_none() => {
                "link: no answer, local pacing".to_string()
            }
            (Pacing::Probing, None) => "link: measuring".to_string(),
            (_, Some(r)) => {
                let mut s = format!("link {}", human_rate(r));
                if let Some(t) = self.rtt() {
                    s += &format!(" rtt {:.0} ms", t * 1000.0);
                }
                if self.pacing == Pacing::Local {
                    s += " (no answer)";
                }
                s
            }
            (_, None) => "link: measuring".to_string(),
        }
    }
}

/// Bytes a second for people: `480 KB/s`, `12.5 MB/s`.
fn human_rate(r: f64) -> String {
    if r >= 10e6 {
        format!("{:.0} MB/s", r / 1e6)
    } else if r >= 1e6 {
        format!("{:.1} MB/s", r / 1e6)
    } else {
        format!("{:.0} KB/s", r / 1e3)
    }
}

fn push_window<T>(w: &mut VecDeque<T>, v: T) {
    if w.len() == WINDOW {
        w.pop_front();
    }
    w.push_back(v);
}

/// The rung to draw a moving frame at: from `current`, one rung better when that fits
/// the `budget`, else the first from `current` down the ladder that fits, else the
/// last. `cost(rung)` plans the frame at a rung and returns its bytes; the rung
/// returned is always the one planned last. No budget (a fast or an unmeasured link):
/// the top rung.
pub fn choose_rung(
    current: usize,
    budget: Option<usize>,
    mut cost: impl FnMut(usize) -> usize,
) -> usize {
    let last = LADDER.len() - 1;
    let Some(budget) = budget else {
        cost(0);
        return 0;
    };
    let mut rung = current.min(last);
    if rung > 0 && cost(rung - 1) <= budget {
        return rung - 1;
    }
    while cost(rung) > budget && rung < last {
        rung += 1;
    }
    rung
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: Duration = Duration::from_millis(1);

    /// A frame of `bytes` written at `t0 + sent` ms, between two questions.
    fn frame(link: &mut Link, t0: Instant, sent: u64, bytes: usize) {
        link.wrote(t0 + MS * sent as u32, bytes, true);
    }

    #[test]
    fn at_most_two_frames_are_unanswered() {
        let t0 = Instant::now();
        let mut link = Link::new(None);
        link.wrote(t0, 4, false);
        assert_eq!(link.gate(t0), Gate::Open);
        frame(&mut link, t0, 1, 1000);
        assert_eq!(link.gate(t0), Gate::Answer(Some(t0 + MS * 1000)));
        link.answer(t0 + MS * 20); // the question alone
        assert_eq!(link.pacing(), Pacing::Answers);
        assert_eq!(link.gate(t0 + MS * 20), Gate::Open);
        frame(&mut link, t0, 21, 1000);
        assert!(matches!(link.gate(t0 + MS * 21), Gate::Answer(Some(_))));
        // The answer before the first frame is not the answer after it.
        link.answer(t0 + MS * 30);
        assert!(matches!(link.gate(t0 + MS * 30), Gate::Answer(Some(_))));
        link.answer(t0 + MS * 45);
        assert_eq!(link.gate(t0 + MS * 45), Gate::Open);
        assert_eq!(link.owed(), 2);
    }

    #[test]
    fn a_terminal_that_does_not_answer_gets_local_pacing_and_a_late_answer_brings_it_back() {
        let t0 = Instant::now();
        let mut link = Link::new(None);
        link.wrote(t0, 4, false);
        frame(&mut link, t0, 10, 100);
        link.tick(t0 + MS * 999);
        assert_eq!(link.pacing(), Pacing::Probing);
        assert_eq!(link.gate(t0 + MS * 999), Gate::Answer(Some(t0 + MS * 1000)));
        link.tick(t0 + MS * 1000);
        assert_eq!(link.pacing(), Pacing::Local);
        assert!(!link.asking());
        assert_eq!(link.gate(t0 + MS * 1000), Gate::Open);
        assert_eq!(link.describe(), "link: no answer, local pacing");
        frame(&mut link, t0, 1100, 100);
        assert_eq!(link.owed(), 0, "no questions while pacing locally");
        link.answer(t0 + MS * 1500);
        assert_eq!(link.pacing(), Pacing::Answers);
        assert_eq!(link.owed(), 0);
    }

    #[test]
    fn lost_answers_are_written_off_and_forget_clears_them() {
        let t0 = Instant::now();
        let mut link = Link::new(None);
        link.wrote(t0, 4, false);
        link.answer(t0 + MS * 5);
        frame(&mut link, t0, 10, 100);
        frame(&mut link, t0, 20, 100);
        assert_eq!(link.gate(t0 + MS * 30), Gate::Answer(Some(t0 + MS * 3010)));
        link.tick(t0 + MS * 3010);
        assert_eq!(link.owed(), 2);
        assert_eq!(link.gate(t0 + MS * 3010), Gate::Open);
        link.forget();
        assert_eq!(link.owed(), 0);
        assert_eq!(link.pacing(), Pacing::Answers);
    }

    /// A simulated link of `rate` bytes a second and `rtt` seconds, kept as busy as two
    /// frames on the way allow, with frames of `bytes` a `gap` of seconds apart at
    /// least (a frame rate the link may or may not keep up with): the estimates come out
    /// within a few percent either way.
    fn measured(rate: f64, rtt: f64, bytes: usize, gap: f64) -> Link {
        measured_with_burst(rate, rtt, bytes, &[gap], 0.0)
    }

    /// [`measured`] with the frames' gaps taken in turn from `gaps`, on a link that
    /// after a pause carries up to `burst` bytes at once (a token bucket, as a traffic
    /// shaper is).
    fn measured_with_burst(rate: f64, rtt: f64, bytes: usize, gaps: &[f64], burst: f64) -> Link {
        let t0 = Instant::now();
        let at = |s: f64| t0 + Duration::from_secs_f64(s);
        let mut link = Link::new(None);
        let q = QUESTION.len();
        // The question alone, then frames; answers come in order, one for each question.
        link.wrote(at(0.0), q, false);
        let mut carried_to = q as f64 / rate;
        let mut answers = vec![carried_to + rtt];
        let mut frame_ends = vec![0usize];
        let mut answered = 0;
        let mut sent = 0.0f64;
        for k in 1..60 {
            // Frame k waits for frame k − 2's last answer, and for the frame interval.
            if k >= 2 {
                let wait = answers[frame_ends[k - 2]];
                while answered <= frame_ends[k - 2] {
                    link.answer(at(answers[answered]));
                    answered += 1;
                }
                sent = sent.max(wait);
            }
            sent += if k >= 2 { gaps[k % gaps.len()] } else { 0.0 };
            // Credit for the pause, up to the burst: carried at once, the lead first.
            let mut credit = ((sent - carried_to).max(0.0) * rate).min(burst);
            carried_to = carried_to.max(sent);
            for part in [q, bytes + q] {
                let now = (part as f64).min(credit);
                credit -= now;
                carried_to += (part as f64 - now) / rate;
                answers.push(carried_to + rtt);
            }
            frame_ends.push(answers.len() - 1);
            link.wrote(at(sent), bytes + 2 * q, true);
        }
        link
    }

    #[test]
    fn the_rate_and_round_trip_are_measured_from_the_answers() {
        for (rate, rtt, bytes, gap) in [
            (64e3, 0.04, 4000, 0.0),
            (256e3, 0.02, 9000, 0.0),
            (64e3, 0.2, 2000, 0.0),
            // Frames far smaller than the link carries, a frame interval apart.
            (64e3, 0.04, 600, 0.033),
            (10e6, 0.001, 10_000, 0.033),
        ] {
            let link = measured(rate, rtt, bytes, gap);
            let r = link.rate().unwrap();
            assert!((r / rate - 1.0).abs() < 0.05, "{rate}: measured {r}");
            let t = link.rtt().unwrap();
            assert!((t - rtt).abs() < 0.002 + rtt * 0.05, "{rtt}: measured {t}");
        }
        let link = measured(64e3, 0.04, 4000, 0.0);
        assert_eq!(link.describe(), "link 64 KB/s rtt 40 ms");
        // A shaper's burst after a pause makes the frame after it look fast; the frames
        // that found the link busy are the ones that tell.
        let gaps = [0.0, 0.0, 0.0, 0.08];
        let r = measured_with_burst(64e3, 0.02, 2000, &gaps, 1500.0)
            .rate()
            .unwrap();
        assert!((r / 64e3 - 1.0).abs() < 0.05, "measured {r}");
    }

    /// Frames that found the link busy set the rate; when none has for two seconds,
    /// the frames that went faster may raise it, by a quarter at most.
    #[test]
    fn the_rate_comes_from_busy_frames_and_grows_slowly_without_them() {
        let t0 = Instant::now();
        let sample = |bytes, secs, at: u32| Sample {
            bytes,
            secs,
            at: t0 + MS * at,
        };
        let mut link = Link::new(None);
        link.busy.push_back(sample(1000, 0.1, 0));
        link.samples.push_back(sample(1000, 0.1, 0));
        link.samples.push_back(sample(1000, 0.01, 1000));
        assert_eq!(link.rate(), Some(10_000.0));
        link.samples.push_back(sample(1000, 0.01, 2500));
        assert_eq!(link.rate(), Some(12_500.0));
        // Nothing busy ever: what the frames show.
        link.busy.clear();
        assert_eq!(link.rate(), Some(3000.0 / 0.12));
    }

    #[test]
    fn max_rate_spaces_frames_by_their_bytes_and_caps_the_rate() {
        let t = Instant::now();
        let mut link = Link::new(Some(10_000));
        // A terminal that does not answer: local pacing, still capped.
        link.wrote(t, 0, false);
        let t0 = t + MS * 1000;
        link.tick(t0);
        assert_eq!(link.pacing(), Pacing::Local);
        // Half a second of bytes, written after a pause: a tenth of a second of the
        // pause counts, so the next may go 0.4 s later.
        link.wrote(t0, 5000, true);
        assert_eq!(link.gate(t0 + MS * 100), Gate::Until(t0 + MS * 400));
        assert_eq!(link.gate(t0 + MS * 400), Gate::Open);
        // Written a little late (rendering took 20 ms): those 20 ms are not lost.
        link.wrote(t0 + MS * 420, 5000, true);
        assert_eq!(link.gate(t0 + MS * 500), Gate::Until(t0 + MS * 900));
        // After a long pause, again only a tenth of a second counts.
        link.wrote(t0 + MS * 3000, 5000, true);
        assert_eq!(link.gate(t0 + MS * 3000), Gate::Until(t0 + MS * 3400));
        assert_eq!(link.rate(), Some(10_000.0));
        assert_eq!(link.budget(Duration::from_millis(100)), Some(900));
    }

    /// The ladder's choices, from the bytes of one frame at each rung.
    #[test]
    fn the_rung_is_the_best_that_fits_the_budget() {
        // The spinning cube's bytes a frame at each rung (benches/ladder.rs).
        let costs = [
            13_180, 6_165, 4_377, 3_510, 2_909, 2_264, 1_903, 1_432, 1_145, 893, 774,
        ];
        assert_eq!(costs.len(), LADDER.len());
        let interval = Duration::from_secs_f64(1.0 / 30.0);
        let budget = |rate: f64| Some((rate * interval.as_secs_f64() * HEADROOM) as usize);
        // The rung chosen from `current`, and the rungs planned on the way.
        let pick = |current, b| {
            let mut planned = Vec::new();
            let rung = choose_rung(current, b, |r| {
                planned.push(r);
                costs[r]
            });
            (rung, planned)
        };
        // Unknown or fast: exact.
        assert_eq!(pick(3, None), (0, vec![0]));
        assert_eq!(pick(0, budget(100e6)).0, 0);
        // 256 KB/s at 30 fps: 7.7 KB a frame; from exact, one step.
        assert_eq!(pick(0, budget(256e3)).0, 1);
        // 64 KB/s: 1.9 KB a frame; step by step down to the rung that fits (reuse 8).
        assert_eq!(pick(0, budget(64e3)), (6, vec![0, 1, 2, 3, 4, 5, 6]));
        // Room again: one rung back up a frame, tried first.
        assert_eq!(pick(8, budget(256e3)), (7, vec![7]));
        // No room one rung up: stay.
        assert_eq!(pick(8, budget(40e3)), (8, vec![7, 8]));
        // Nothing fits: the last rung, and the frame rate drops by itself. The last
        // rung planned is always the one chosen, so that the plan can be committed.
        assert_eq!(pick(10, budget(5e3)), (10, vec![9, 10]));
    }
}
