//! The four-buffer capture ring of spec `vision.md` §6 [§3.4, Fig 3.9]: a capture thread fills
//! buffers from a [`FrameSource`] while the processing side works on the most recently completed
//! one. Capture never waits for processing: when processing falls behind, the oldest completed
//! frame is overwritten and counted as dropped.

use image::RgbImage;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::FrameSource;

/// Number of buffers, as in the thesis.
pub const RING_SIZE: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SlotState {
    Free,
    Filling,
    Ready(u64),
    Processing,
}

struct State {
    images: Vec<Option<RgbImage>>,
    slots: [SlotState; RING_SIZE],
    captured: u64,
    dropped: u64,
    finished: bool,
    error: Option<crate::Error>,
}

struct Shared {
    state: Mutex<State>,
    ready: Condvar,
    stop: AtomicBool,
}

/// Counters of the ring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct RingStats {
    /// Frames the capture thread completed.
    pub captured: u64,
    /// Completed frames overwritten before processing took them.
    pub dropped: u64,
    /// Frames handed to processing.
    pub processed: u64,
}

/// A captured frame lent to the processing side; give it back with [`Ring::release`].
pub struct Captured {
    /// Capture sequence number (0-based; gaps are dropped frames).
    pub seq: u64,
    /// The image.
    pub image: RgbImage,
    slot: usize,
}

/// The ring and its capture thread.
pub struct Ring {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    processed: u64,
}

impl Ring {
    /// Starts capturing from `source`; with `pace = Some(fps)` the capture thread delivers frames
    /// at that rate (a live camera), otherwise as fast as the source gives them.
    pub fn start(mut source: Box<dyn FrameSource>, pace: Option<f64>) -> Ring {
        let (w, h) = source.size();
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                images: (0..RING_SIZE).map(|_| Some(RgbImage::new(w, h))).collect(),
                slots: [SlotState::Free; RING_SIZE],
                captured: 0,
                dropped: 0,
                finished: false,
                error: None,
            }),
            ready: Condvar::new(),
            stop: AtomicBool::new(false),
        });
        let s = shared.clone();
        let thread = std::thread::spawn(move || {
            let start = Instant::now();
            let mut seq = 0u64;
            while !s.stop.load(Ordering::Relaxed) {
                if let Some(fps) = pace {
                    let due = start + Duration::from_secs_f64(seq as f64 / fps);
                    let now = Instant::now();
                    if due > now {
                        std::thread::sleep(due - now);
                    }
                }
                // Pick a free slot, else overwrite the oldest completed frame: never wait.
                let slot = {
                    let mut st = s.state.lock().unwrap();
                    let free = st.slots.iter().position(|x| *x == SlotState::Free);
                    let slot = free.unwrap_or_else(|| {
                        let oldest = (0..RING_SIZE)
                            .filter_map(|i| match st.slots[i] {
                                SlotState::Ready(q) => Some((q, i)),
                                _ => None,
                            })
                            .min()
                            .map(|(_, i)| i)
                            .expect("with one buffer filling and one processing, two are ready");
                        st.dropped += 1;
                        oldest
                    });
                    st.slots[slot] = SlotState::Filling;
                    slot
                };
                let frame = source.next_frame();
                let mut st = s.state.lock().unwrap();
                match frame {
                    Ok(Some(img)) => {
                        st.images[slot] = Some(img);
                        st.slots[slot] = SlotState::Ready(seq);
                        st.captured += 1;
                        seq += 1;
                    }
                    Ok(None) => {
                        st.slots[slot] = SlotState::Free;
                        st.finished = true;
                    }
                    Err(e) => {
                        st.slots[slot] = SlotState::Free;
                        st.error = Some(e);
                        st.finished = true;
                    }
                }
                let done = st.finished;
                drop(st);
                s.ready.notify_all();
                if done {
                    break;
                }
            }
        });
        Ring {
            shared,
            thread: Some(thread),
            processed: 0,
        }
    }

    /// Waits for the newest completed frame (older completed ones are dropped); `Ok(None)` when
    /// the source has ended and every frame was taken.
    pub fn take_newest(&mut self) -> crate::Result<Option<Captured>> {
        let mut st = self.shared.state.lock().unwrap();
        loop {
            let newest = (0..RING_SIZE)
                .filter_map(|i| match st.slots[i] {
                    SlotState::Ready(q) => Some((q, i)),
                    _ => None,
                })
                .max();
            if let Some((seq, slot)) = newest {
                // Always process the most recent buffer; stale ones are dropped.
                for i in 0..RING_SIZE {
                    if matches!(st.slots[i], SlotState::Ready(q) if q < seq) {
                        st.slots[i] = SlotState::Free;
                        st.dropped += 1;
                    }
                }
                st.slots[slot] = SlotState::Processing;
                let image = st.images[slot].take().expect("ready slot holds an image");
                self.processed += 1;
                return Ok(Some(Captured { seq, image, slot }));
            }
            if st.finished {
                return match st.error.take() {
                    Some(e) => Err(e),
                    None => Ok(None),
                };
            }
            st = self.shared.ready.wait(st).unwrap();
        }
    }

    /// Returns a frame's buffer to the ring.
    pub fn release(&mut self, c: Captured) {
        let mut st = self.shared.state.lock().unwrap();
        st.images[c.slot] = Some(c.image);
        st.slots[c.slot] = SlotState::Free;
    }

    /// Counters so far.
    pub fn stats(&self) -> RingStats {
        let st = self.shared.state.lock().unwrap();
        RingStats {
            captured: st.captured,
            dropped: st.dropped,
            processed: self.processed,
        }
    }
}

impl Drop for Ring {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Counter {
        n: u32,
        limit: u32,
        delay: Duration,
    }

    impl FrameSource for Counter {
        fn size(&self) -> (u32, u32) {
            (4, 4)
        }
        fn next_frame(&mut self) -> crate::Result<Option<RgbImage>> {
            if self.n >= self.limit {
                return Ok(None);
            }
            std::thread::sleep(self.delay);
            self.n += 1;
            let mut img = RgbImage::new(4, 4);
            img.as_mut()[0] = (self.n % 256) as u8;
            Ok(Some(img))
        }
    }

    #[test]
    fn fast_processing_sees_frames_in_order_and_accounts_for_all() {
        let mut ring = Ring::start(
            Box::new(Counter {
                n: 0,
                limit: 50,
                delay: Duration::from_millis(1),
            }),
            None,
        );
        let mut seqs = Vec::new();
        while let Some(c) = ring.take_newest().unwrap() {
            seqs.push(c.seq);
            assert_eq!(c.image.as_raw()[0] as u64, c.seq + 1);
            ring.release(c);
        }
        // Thread scheduling decides whether a frame is ever overtaken (a loaded machine can
        // drop one), so the test checks what must always hold: increasing numbers, the newest
        // frame delivered last, and every captured frame either processed or dropped.
        assert!(seqs.windows(2).all(|w| w[0] < w[1]), "{seqs:?}");
        assert_eq!(seqs.last(), Some(&49));
        let s = ring.stats();
        assert_eq!(s.captured, 50);
        assert_eq!(s.processed, seqs.len() as u64);
        assert_eq!(s.processed + s.dropped, s.captured);
    }

    #[test]
    fn slow_processing_drops_frames_but_capture_never_waits() {
        // Capture at 1 kHz, processing takes 5 ms per frame: most frames must be dropped, the
        // ones processed are the newest available and their numbers only increase.
        let mut ring = Ring::start(
            Box::new(Counter {
                n: 0,
                limit: 200,
                delay: Duration::ZERO,
            }),
            Some(1000.0),
        );
        let mut last = None;
        while let Some(c) = ring.take_newest().unwrap() {
            if let Some(l) = last {
                assert!(c.seq > l);
            }
            last = Some(c.seq);
            std::thread::sleep(Duration::from_millis(5));
            ring.release(c);
        }
        let s = ring.stats();
        assert_eq!(s.captured, 200, "capture completed every frame on schedule");
        assert_eq!(s.captured, s.processed + s.dropped);
        assert!(s.dropped > 50, "{s:?}");
    }
}
