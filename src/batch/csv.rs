//! The batch's rows as CSV (`batch --csv`): one line per recording, a column per row field and
//! one per vital's mean P, through the `csv` crate (quoting as RFC 4180 asks). A cell left empty
//! is a value that does not exist: no T_comp, an unobserved vital.

use std::path::Path;

use super::{BatchError, Row};

fn num(x: Option<f64>, digits: usize) -> String {
    x.filter(|v| v.is_finite()).map(|v| format!("{v:.digits$}")).unwrap_or_default()
}

/// The CSV header: the row fields, then `<vital>.mean_p` per vital in registry order.
pub fn csv_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "file",
        "label",
        "reached",
        "t_comp_s",
        "average_health",
        "lowest_health",
        "adverse_events",
        "adverse_seconds",
        "ticks",
        "duration_s",
        "warnings",
    ]
    .map(String::from)
    .to_vec();
    h.extend(crate::vitals::registry().iter().map(|v| format!("{}.mean_p", v.id())));
    h
}

/// The cells of one row, in the order of [`csv_header`].
fn cells(r: &Row) -> Vec<String> {
    let mut cells = vec![
        r.file.display().to_string(),
        r.label.clone(),
        r.reached.to_string(),
        num(r.t_comp_s, 3),
        num(r.average_health, 6),
        num(r.lowest_health, 6),
        r.adverse_events.to_string(),
        format!("{:.3}", r.adverse_seconds),
        r.ticks.to_string(),
        format!("{:.3}", r.duration_s),
        r.warnings.to_string(),
    ];
    for v in crate::vitals::registry() {
        let p = r.mean_p.iter().find(|(id, _)| id == v.id()).and_then(|(_, p)| *p);
        cells.push(num(p, 6));
    }
    cells
}

/// A CSV writer as the batch writes: `,` between cells, `\n` after each line, a cell quoted
/// only where it holds a comma, a quote or a line break.
fn writer<W: std::io::Write>(out: W) -> ::csv::Writer<W> {
    ::csv::WriterBuilder::new().terminator(::csv::Terminator::Any(b'\n')).from_writer(out)
}

/// Writes the rows as CSV; an empty cell is a value that does not exist (no T_comp, an
/// unobserved vital).
pub fn write_csv(rows: &[Row], out: &mut dyn std::io::Write) -> std::io::Result<()> {
    let mut w = writer(out);
    w.write_record(csv_header())?;
    for r in rows {
        w.write_record(cells(r))?;
    }
    w.flush()
}

/// Writes the rows to the CSV file `path`, atomically ([`crate::output::write_atomic`]).
pub fn save_csv(rows: &[Row], path: &Path) -> Result<(), BatchError> {
    crate::output::write_atomic(path, |f| write_csv(rows, f))
        .map_err(|source| BatchError::Io { path: path.to_owned(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One cell as the batch's writer writes it.
    fn csv_field(s: &str) -> String {
        let mut out = Vec::new();
        let mut w = writer(&mut out);
        w.write_record([s, "next"]).unwrap();
        drop(w);
        let line = String::from_utf8(out).unwrap();
        line.strip_suffix(",next\n").unwrap_or(&line).to_owned()
    }

    #[test]
    fn csv_fields_with_commas_are_quoted() {
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("plain"), "plain");
    }
}
