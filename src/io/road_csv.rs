//! Road profile CSV: a header row naming `t` (s) and `zf` (m), optionally `zr` (m); other
//! columns are ignored; `t` strictly increasing. Without `zr` the rear wheel sees the front
//! profile delayed by the wheelbase.

use crate::road::RoadSamples;

/// A refused CSV: the 1-based line number and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("line {line}: {reason}")]
pub struct CsvError {
    pub line: usize,
    pub reason: String,
}

fn err(line: usize, reason: impl Into<String>) -> CsvError {
    CsvError { line, reason: reason.into() }
}

pub fn parse_road_csv(text: &str) -> Result<RoadSamples, CsvError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hline, header) = lines.next().ok_or_else(|| err(1, "empty file: expected a header row with columns t and zf"))?;
    let cols: Vec<&str> = header.split(',').map(|c| c.trim()).collect();
    let find = |name: &str| cols.iter().position(|c| c.eq_ignore_ascii_case(name));
    let it = find("t").ok_or_else(|| err(hline, format!("header has no 't' column (found: {})", cols.join(", "))))?;
    let izf = find("zf").ok_or_else(|| err(hline, format!("header has no 'zf' column (found: {})", cols.join(", "))))?;
    let izr = find("zr");
    let mut out = RoadSamples { zr: izr.map(|_| Vec::new()), ..Default::default() };
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').map(|c| c.trim()).collect();
        if fields.len() != cols.len() {
            return Err(err(n, format!("{} fields, the header has {}", fields.len(), cols.len())));
        }
        let num = |i: usize, what: &str| -> Result<f64, CsvError> {
            let v: f64 = fields[i].parse().map_err(|_| err(n, format!("{what} = '{}' is not a number", fields[i])))?;
            if !v.is_finite() {
                return Err(err(n, format!("{what} = {v} is not finite")));
            }
            Ok(v)
        };
        let t = num(it, "t")?;
        if let Some(&last) = out.t.last() {
            if t <= last {
                return Err(err(n, format!("t = {t} s is not after the previous t = {last} s (t must strictly increase)")));
            }
        }
        out.t.push(t);
        out.zf.push(num(izf, "zf")?);
        if let (Some(i), Some(zr)) = (izr, out.zr.as_mut()) {
            zr.push(num(i, "zr")?);
        }
    }
    if out.t.len() < 2 {
        return Err(err(hline, "at least two samples are needed"));
    }
    Ok(out)
}

/// Write samples in the same format (for tests and for exporting a generated road).
pub fn write_road_csv(s: &RoadSamples) -> String {
    let mut out = String::from(if s.zr.is_some() { "t,zf,zr\n" } else { "t,zf\n" });
    for i in 0..s.t.len() {
        match &s.zr {
            Some(zr) => out.push_str(&format!("{:?},{:?},{:?}\n", s.t[i], s.zf[i], zr[i])),
            None => out.push_str(&format!("{:?},{:?}\n", s.t[i], s.zf[i])),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses_with_line_numbers() {
        let ok = parse_road_csv("x,t,zf\n9,0,0.0\n9,0.5,0.01\n").unwrap();
        assert_eq!(ok.t, vec![0.0, 0.5]);
        assert!(ok.zr.is_none());
        let back = parse_road_csv(&write_road_csv(&ok)).unwrap();
        assert_eq!(back, ok);
        let e = parse_road_csv("t,zf\n0,0\n0,1\n").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.reason.contains("strictly increase"), "{e}");
        let e = parse_road_csv("t,zf\n0,0\n1,abc\n").unwrap_err();
        assert_eq!((e.line, e.reason.contains("not a number")), (3, true));
        assert_eq!(parse_road_csv("time,zf\n0,0\n").unwrap_err().line, 1);
        assert_eq!(parse_road_csv("t,zf\n0,0\n1,0,3\n").unwrap_err().line, 3);
    }
}
