//! The event log: the run's events (as every view words them), the operator's actions and the
//! threads' notices, newest last.

use super::top_bar::level_colour;
use crate::telemetry::NoticeLevel;
use egui::RichText;

/// One line of the event log.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Simulated time, s.
    pub time_s: f64,
    /// How much it matters (its colour).
    pub level: NoticeLevel,
    /// What happened.
    pub text: String,
}

/// Lines kept in the event log.
const MAX_EVENTS: usize = 500;

/// Lines the window shows.
pub const SHOWN: usize = 8;

/// The event log: at most 500 lines, the oldest dropped.
#[derive(Clone, Debug, Default)]
pub struct EventLog {
    entries: std::collections::VecDeque<Event>,
}

impl EventLog {
    /// Adds a line.
    pub fn push(&mut self, time_s: f64, level: NoticeLevel, text: String) {
        self.entries.push_back(Event {
            time_s,
            level,
            text,
        });
        if self.entries.len() > MAX_EVENTS {
            self.entries.pop_front();
        }
    }

    /// Adds an information line.
    pub fn info(&mut self, time_s: f64, text: String) {
        self.push(time_s, NoticeLevel::Info, text);
    }

    /// The lines, oldest first.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &Event> {
        self.entries.iter()
    }

    /// The newest eight lines, newest first, in rows of their own: the log always takes the
    /// same height, so that the panels under it do not move as lines arrive.
    pub fn ui(&self, ui: &mut egui::Ui) {
        ui.heading("Events");
        let mut shown = self.entries.iter().rev().take(SHOWN);
        for _ in 0..SHOWN {
            match shown.next() {
                Some(e) => {
                    let text = RichText::new(format!("{:8.3} s  {}", e.time_s, e.text)).small();
                    ui.add(
                        egui::Label::new(match e.level {
                            NoticeLevel::Info => text,
                            level => text.color(level_colour(level)),
                        })
                        .truncate(),
                    );
                }
                None => {
                    ui.label(RichText::new(" ").small());
                }
            }
        }
    }
}
