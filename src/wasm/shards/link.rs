//! The buffer protocol between a run's worker and one helper worker: [`CONTROL_BYTES`] of `Int32`
//! control words at the start of a `SharedArrayBuffer`, then the payload. The trainer sends a
//! request (its op and payload), bumps `REQUEST` and notifies; the helper, blocked in
//! `Atomics.wait` on `REQUEST`, does it, writes the reply, sets `REPLY` to the request's number
//! and notifies. What the payloads hold is `codec`'s.

use js_sys::{Atomics, Int32Array, SharedArrayBuffer, Uint8Array};
use wasm_bindgen::JsError;

/// Bytes of control words at the start of each helper's buffer.
pub(super) const CONTROL_BYTES: u32 = 32;
/// Bytes of a helper's buffer, control words and payload (a policy to evaluate, or the steps of
/// up to ~10,000 envs).
pub(super) const BUFFER_BYTES: u32 = 1 << 20;
const REQUEST: u32 = 0; // the number of the newest request
const OP: u32 = 1;
const LEN: u32 = 2; // the request's payload bytes
const REPLY: u32 = 3; // the number of the request last answered
const REPLY_LEN: u32 = 4;
const STATUS: u32 = 5; // 0: done; 1: failed (the payload is the message)
pub(super) const OP_STEP: i32 = 1;
pub(super) const OP_RESET: i32 = 2;
pub(super) const OP_STOP: i32 = 3;
pub(super) const OP_EVAL: i32 = 4;
/// How long the trainer waits for a helper before calling the run broken.
const TIMEOUT_MS: f64 = 30_000.0;

/// A helper's two views of its buffer.
pub(super) struct Link {
    control: Int32Array,
    payload: Uint8Array,
}

impl Link {
    pub(super) fn new(buffer: &SharedArrayBuffer) -> Result<Link, String> {
        if buffer.byte_length() != BUFFER_BYTES {
            return Err(format!("an env shard's buffer must be {BUFFER_BYTES} bytes, got {}", buffer.byte_length()));
        }
        Ok(Link {
            control: Int32Array::new_with_byte_offset_and_length(buffer, 0, CONTROL_BYTES / 4),
            payload: Uint8Array::new_with_byte_offset(buffer, CONTROL_BYTES),
        })
    }

    fn get(&self, word: u32) -> i32 {
        Atomics::load(&self.control, word).expect("an Int32Array on a SharedArrayBuffer")
    }

    fn put(&self, word: u32, value: i32) {
        Atomics::store(&self.control, word, value).expect("an Int32Array on a SharedArrayBuffer");
    }

    fn write(&self, bytes: &[u8]) -> Result<(), String> {
        if bytes.len() > self.payload.length() as usize {
            return Err(format!(
                "{} bytes do not fit an env shard's {}-byte buffer",
                bytes.len(),
                self.payload.length()
            ));
        }
        self.payload.subarray(0, bytes.len() as u32).copy_from(bytes);
        Ok(())
    }

    fn read(&self, len: i32) -> Vec<u8> {
        let mut out = vec![0u8; len.max(0) as usize];
        self.payload.subarray(0, out.len() as u32).copy_to(&mut out);
        out
    }

    /// The trainer's side: sends a request.
    pub(super) fn send_request(&self, op: i32, payload: &[u8]) -> Result<(), String> {
        self.write(payload)?;
        self.put(OP, op);
        self.put(LEN, payload.len() as i32);
        Atomics::add(&self.control, REQUEST, 1).expect("Atomics.add");
        Atomics::notify(&self.control, REQUEST).expect("Atomics.notify");
        Ok(())
    }

    /// The helper's side: waits until a request is pending (returns its op and payload).
    pub(super) fn wait_request(&self) -> Result<(i32, Vec<u8>), JsError> {
        let seen = self.get(REPLY);
        while self.get(REQUEST) == seen {
            Atomics::wait(&self.control, REQUEST, seen).map_err(|e| JsError::new(&format!("{e:?}")))?;
        }
        Ok((self.get(OP), self.read(self.get(LEN))))
    }

    /// The helper's side: answers the pending request with its reply or, if it failed (or does
    /// not fit the buffer), with the reason.
    pub(super) fn send_reply(&self, reply: Result<Vec<u8>, String>) {
        let (status, bytes) = match reply.and_then(|bytes| self.write(&bytes).map(|()| bytes)) {
            Ok(bytes) => (0, bytes.len()),
            Err(why) => {
                let why = why.into_bytes();
                let fits = &why[..why.len().min(self.payload.length() as usize)];
                let _ = self.write(fits);
                (1, fits.len())
            }
        };
        self.put(REPLY_LEN, bytes as i32);
        self.put(STATUS, status);
        self.put(REPLY, self.get(REQUEST));
        Atomics::notify(&self.control, REPLY).expect("Atomics.notify");
    }

    /// The trainer's side: waits for the reply to the newest request.
    pub(super) fn wait_reply(&self, who: usize) -> Result<Vec<u8>, String> {
        let want = self.get(REQUEST);
        loop {
            let got = self.get(REPLY);
            if got == want {
                break;
            }
            let r = Atomics::wait_with_timeout(&self.control, REPLY, got, TIMEOUT_MS)
                .map_err(|e| format!("env worker {who}: Atomics.wait is not allowed here ({e:?})"))?;
            if r == "timed-out" {
                return Err(format!("env worker {who} did not answer within {} s", TIMEOUT_MS / 1000.0));
            }
        }
        let body = self.read(self.get(REPLY_LEN));
        if self.get(STATUS) != 0 {
            return Err(format!("env worker {who}: {}", String::from_utf8_lossy(&body)));
        }
        Ok(body)
    }
}
