//! The few things that differ between native and the browser: picking,
//! saving and timing.

use std::sync::mpsc::Sender;

/// What a picked file is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PickFor {
    /// The trial to calibrate.
    Trial,
    /// A second trial to compare with (*Compare with…*).
    Compare,
    /// Another chain (*Open model JSON…*).
    Model,
    /// A lab's marker file and glove log (*Open lab recordings…*; several at once).
    Lab,
    /// Students' class records (the teacher view's *Open records…*; several at once).
    ClassRecords,
}

impl PickFor {
    /// Whether the picker takes several files at once.
    fn several(self) -> bool {
        matches!(self, PickFor::Lab | PickFor::ClassRecords)
    }

    /// The picker's filter: its name and the file endings it offers.
    fn filter(self) -> (&'static str, &'static [&'static str]) {
        match self {
            PickFor::Trial | PickFor::Compare => ("trial", &["csv", "json"]),
            PickFor::Model => ("model", &["json"]),
            PickFor::Lab => ("marker file or glove log", &["c3d", "trc", "tsv", "csv", "txt"]),
            PickFor::ClassRecords => ("class record", &["json"]),
        }
    }
}

/// A file picked or dropped by the user: what it is for, its name, and its
/// bytes or why they could not be read (never an empty stand-in, which would
/// read as "empty file").
pub type Picked = (PickFor, String, Result<Vec<u8>, String>);

/// Reads a picked or dropped file natively, within its kind's byte limit.
#[cfg(not(target_arch = "wasm32"))]
fn read_picked(path: &std::path::Path, purpose: PickFor) -> Picked {
    let bytes = match purpose {
        PickFor::Model => crate::error::read_file(path, crate::limits::MAX_MODEL_BYTES, "MAX_MODEL_BYTES"),
        PickFor::Lab => crate::error::read_file(path, crate::limits::MAX_LAB_BYTES, "MAX_LAB_BYTES"),
        PickFor::Trial | PickFor::Compare | PickFor::ClassRecords => {
            crate::error::read_file(path, crate::limits::MAX_TRIAL_BYTES, "MAX_TRIAL_BYTES")
        }
    };
    (purpose, path.display().to_string(), bytes.map_err(|e| e.to_string()))
}

/// Opens a file picker; the chosen file arrives on `tx`.
pub fn pick_file(tx: Sender<Picked>, ctx: egui::Context, purpose: PickFor) {
    let (name, endings) = purpose.filter();
    #[cfg(not(target_arch = "wasm32"))]
    std::thread::spawn(move || {
        let dialog = rfd::FileDialog::new().add_filter(name, endings);
        let paths = if purpose.several() { dialog.pick_files() } else { dialog.pick_file().map(|p| vec![p]) };
        for path in paths.unwrap_or_default() {
            let _ = tx.send(read_picked(&path, purpose));
        }
        ctx.request_repaint();
    });
    #[cfg(target_arch = "wasm32")]
    wasm_bindgen_futures::spawn_local(async move {
        let dialog = rfd::AsyncFileDialog::new().add_filter(name, endings);
        let files =
            if purpose.several() { dialog.pick_files().await } else { dialog.pick_file().await.map(|f| vec![f]) };
        for file in files.unwrap_or_default() {
            let bytes = file.read().await;
            let _ = tx.send((purpose, file.file_name(), Ok(bytes)));
        }
        ctx.request_repaint();
    });
}

/// Reads files dropped on the window.
pub fn take_dropped(ctx: &egui::Context, tx: &Sender<Picked>) {
    let dropped = ctx.input(|i| i.raw.dropped_files.clone());
    for f in dropped {
        // Natively a drop is a path, read here within the byte limit; on the
        // web the browser hands the bytes over asynchronously.
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = tx.send(read_picked(f.path(), PickFor::Trial));
        }
        #[cfg(target_arch = "wasm32")]
        {
            let tx = tx.clone();
            let ctx = ctx.clone();
            let name = f.path().display().to_string();
            wasm_bindgen_futures::spawn_local(async move {
                let bytes = f.bytes_async().await.map_err(|e| format!("{name}: cannot read: {e}"));
                let _ = tx.send((PickFor::Trial, name, bytes));
                ctx.request_repaint();
            });
        }
    }
}

/// Saves text: a save dialog natively, a download in the browser.
pub fn save_text(file_name: &str, text: String) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        let name = file_name.to_string();
        std::thread::spawn(move || {
            if let Some(path) = rfd::FileDialog::new().set_file_name(name).save_file() {
                if let Err(e) = std::fs::write(&path, text) {
                    log::error!("cannot write {}: {e}", path.display());
                }
            }
        });
    }
    #[cfg(target_arch = "wasm32")]
    download(file_name, &text);
}

/// Offers `text` as a file download.
#[cfg(target_arch = "wasm32")]
fn download(file_name: &str, text: &str) {
    let result = (|| -> Result<(), wasm_bindgen::JsValue> {
        let parts = js_sys::Array::of1(&wasm_bindgen::JsValue::from_str(text));
        let opts = web_sys::BlobPropertyBag::new();
        opts.set_type(if file_name.ends_with(".csv") { "text/csv" } else { "application/json" });
        let blob = web_sys::Blob::new_with_str_sequence_and_options(&parts, &opts)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob)?;
        let document = web_sys::window().and_then(|w| w.document()).ok_or("no document")?;
        use wasm_bindgen::JsCast;
        let a: web_sys::HtmlAnchorElement = document.create_element("a")?.dyn_into()?;
        a.set_href(&url);
        a.set_download(file_name);
        a.click();
        web_sys::Url::revoke_object_url(&url)
    })();
    if let Err(e) = result {
        log::error!("download failed: {e:?}");
    }
}

/// Milliseconds on a monotonic clock.
pub fn now_ms() -> f64 {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use std::sync::OnceLock;
        static START: OnceLock<std::time::Instant> = OnceLock::new();
        START.get_or_init(std::time::Instant::now).elapsed().as_secs_f64() * 1e3
    }
    #[cfg(target_arch = "wasm32")]
    {
        web_sys::window().and_then(|w| w.performance()).map_or(0.0, |p| p.now())
    }
}

/// Now, in UTC, as `YYYY-MM-DDTHH:MM:SSZ` (a class record's export time).
pub fn now_utc() -> String {
    #[cfg(not(target_arch = "wasm32"))]
    let seconds = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs() as i64);
    #[cfg(target_arch = "wasm32")]
    let seconds = (js_sys::Date::now() / 1e3) as i64;
    iso_utc(seconds)
}

/// A UTC time in seconds since 1970 as `YYYY-MM-DDTHH:MM:SSZ` (Howard
/// Hinnant's days-to-civil algorithm).
pub fn iso_utc(seconds: i64) -> String {
    let (days, rem) = (seconds.div_euclid(86_400), seconds.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem / 60 % 60, rem % 60)
}

/// The page's address without its hash (where a class link points);
/// natively the address `cargo xtask serve` serves.
pub fn page_address() -> String {
    #[cfg(target_arch = "wasm32")]
    if let Some(l) = web_sys::window().map(|w| w.location()) {
        if let (Ok(origin), Ok(path)) = (l.origin(), l.pathname()) {
            return format!("{origin}{path}");
        }
    }
    "http://127.0.0.1:8080/".to_string()
}

/// The page's hash without its `#` (the browser); `None` natively.
pub fn location_hash() -> Option<String> {
    #[cfg(target_arch = "wasm32")]
    {
        let h = web_sys::window()?.location().hash().ok()?;
        Some(h.trim_start_matches('#').to_string())
    }
    #[cfg(not(target_arch = "wasm32"))]
    None
}

/// Replaces the page's hash without a reload or a history entry (the browser).
pub fn replace_hash(hash: &str) {
    #[cfg(target_arch = "wasm32")]
    if let Some(h) = web_sys::window().and_then(|w| w.history().ok()) {
        let url = format!("#{hash}");
        let _ = h.replace_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(&url));
    }
    #[cfg(not(target_arch = "wasm32"))]
    let _ = hash;
}
