//! Reading a worker's events without ever being woken by it.
//!
//! Why: a receiver blocked in `recv` is parked, and every event the worker then sends costs it
//! a futex wake-up, a system call of a few microseconds. A short run reports every few
//! episodes, so headless runs, sweeps and benchmarks spent an eighth of their training time
//! waking their own reader. A reader that polls, sleeping a little longer each time it finds
//! nothing, is never parked, and a send is an atomic store again.

use std::time::Duration;

use crossbeam_channel::{Receiver, TryRecvError};

use super::Event;

/// The first pause after an empty poll: a run that ends at once is seen at once.
const FIRST_PAUSE: Duration = Duration::from_micros(200);
/// The longest pause: the end of a run is seen within it, and 200 wake-ups a second cost
/// nothing.
const LONGEST_PAUSE: Duration = Duration::from_millis(5);

/// The events of `rx` in order until the worker drops its end, like `rx.iter()`.
pub fn polled(rx: &Receiver<Event>) -> Polled<'_> {
    Polled {
        rx,
        pause: FIRST_PAUSE,
    }
}

/// See [`polled`].
pub struct Polled<'a> {
    rx: &'a Receiver<Event>,
    pause: Duration,
}

impl Iterator for Polled<'_> {
    type Item = Event;

    fn next(&mut self) -> Option<Event> {
        loop {
            match self.rx.try_recv() {
                Ok(event) => {
                    self.pause = FIRST_PAUSE;
                    return Some(event);
                }
                Err(TryRecvError::Disconnected) => return None,
                Err(TryRecvError::Empty) => {
                    std::thread::sleep(self.pause);
                    self.pause = (self.pause * 2).min(LONGEST_PAUSE);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gives_every_event_in_order_then_ends_when_the_sender_goes() {
        let (tx, rx) = crossbeam_channel::bounded(4);
        let sender = std::thread::spawn(move || {
            for i in 0..50 {
                tx.send(Event::Log(i.to_string())).unwrap();
                if i % 10 == 0 {
                    std::thread::sleep(Duration::from_millis(3));
                }
            }
        });
        let got: Vec<String> = polled(&rx)
            .map(|e| match e {
                Event::Log(s) => s,
                _ => unreachable!(),
            })
            .collect();
        sender.join().unwrap();
        let want: Vec<String> = (0..50).map(|i| i.to_string()).collect();
        assert_eq!(got, want);
    }
}
