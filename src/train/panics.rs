//! A panic on the training thread, turned into a failure the user reads once, in one place.
//!
//! Why: the default hook prints a panic to stderr the moment it happens, which on the screen
//! lands in the middle of the drawing (ratatui's own hook even restores the terminal under
//! the running screen). The worker's panics are instead kept, caught where the trainer is
//! still at hand (so a checkpoint can be written), and reported as [`super::Event::Failed`];
//! panics on any other thread go to the hook installed before.

use std::cell::RefCell;
use std::sync::Once;

/// The training thread's name: the hook keeps panics of threads so named.
pub const WORKER_THREAD: &str = "rltui-worker";

thread_local! {
    static LAST: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installs the hook (once per process; later calls do nothing). Call it after anything
/// else that installs one (ratatui's `init`), since that one is chained behind.
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(chain);
}

/// Installs the hook in front of whatever hook is there now (the screen calls this after
/// ratatui put its own in place, so its terminal restore stays for the other threads).
pub fn chain() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() == Some(WORKER_THREAD) {
            // The message first, where a narrow screen still shows it; the place after.
            let what = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            let place = info
                .location()
                .map(|l| format!(" (at {}:{})", l.file(), l.line()))
                .unwrap_or_default();
            let text = format!("panicked: {what}{place}").replace('\n', " ");
            LAST.with(|l| *l.borrow_mut() = Some(text));
        } else {
            previous(info);
        }
    }));
}

/// The kept message of this thread's last panic, or what the payload says.
pub fn message(payload: &(dyn std::any::Any + Send)) -> String {
    LAST.with(|l| l.borrow_mut().take()).unwrap_or_else(|| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".into())
    })
}
