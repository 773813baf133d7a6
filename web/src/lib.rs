//! The pulloff explorer's engine: the `pulloff` crate compiled to WebAssembly behind one
//! function, [`run`]. A scene goes in as the JSON `pulloff run` reads; out come the files
//! `pulloff run` would write for it (results.json and the CSV tables, byte for byte: the same
//! code, compiled for the browser), or the message `pulloff check` gives for an invalid scene.
//! The page (web/static/) draws the curves from those files.

use wasm_bindgen::prelude::wasm_bindgen;

/// Runs the scene `scene` (JSON text, as in a scene file; data files cannot be read, so fit data
/// must be inline). Returns `["ok", name, contents, name, contents, …]` with every file of the
/// output set, or `["invalid", message]` (what `pulloff check` prints after `error: `), or
/// `["failed", message]` when the outputs could not be produced.
#[wasm_bindgen]
pub fn run(scene: &str) -> Vec<String> {
    let scene = match pulloff::scene::parse(scene) {
        Ok(s) => s,
        Err(e) => return vec!["invalid".into(), e.to_string()],
    };
    match pulloff::report::in_memory(&scene) {
        Ok(files) => {
            let mut out = Vec::with_capacity(1 + 2 * files.len());
            out.push("ok".into());
            for (name, bytes) in files {
                out.push(name);
                // pulloff writes UTF-8; a lossy copy only if a file were not.
                out.push(
                    String::from_utf8(bytes)
                        .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned()),
                );
            }
            out
        }
        Err(e) => vec!["failed".into(), e.to_string()],
    }
}
