//! `newSeed()`: a fresh seed for the page's "new seed" button, drawn from the browser's crypto
//! (`crate::seed`, getrandom's `wasm_js` backend) and returned as a JS number, a whole number
//! in [0, 2⁵³ − 1] that the page shows, keeps in the URL and any run accepts back.

use wasm_bindgen::prelude::*;

use super::js_err;

/// A seed drawn from `crypto.getRandomValues`; throws if the browser's crypto is unavailable.
#[wasm_bindgen(js_name = newSeed)]
pub fn new_seed() -> Result<f64, JsError> {
    // Exact: every seed drawn is at most 2⁵³ − 1.
    crate::seed::draw().map(|s| s as f64).map_err(js_err)
}
