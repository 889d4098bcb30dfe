//! How the page writes numbers and text: HTML escapes, table numbers,
//! p-values, and the rounding of the charts' values. One module, so the page
//! and its parts (tables, charts, the search section) share it.

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A number for a table: 1 decimal, "—" when undefined.
pub fn n1(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.1}")
    } else {
        "—".into()
    }
}

/// A p-value with three significant digits, in exponent form when tiny.
pub fn p_value(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.2e}")
    } else {
        format!("{p:.3}")
    }
}

/// A value rounded to 0.1, as the charts show returns.
pub fn round(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

/// A JSON value as one CSV cell after a comma: quoted, its quotes doubled, where it holds a comma or a quote (a list).
pub fn csv_cell(v: &serde_json::Value) -> String {
    match v.to_string() {
        t if t.contains([',', '"']) => format!(",\"{}\"", t.replace('"', "\"\"")),
        t => format!(",{t}"),
    }
}
