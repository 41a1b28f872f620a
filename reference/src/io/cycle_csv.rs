//! Reading a drive cycle from CSV (`time_s,speed_mps`; other columns are
//! ignored).

use super::files::strip_bom;
use crate::cycle::{DriveCycle, MAX_CYCLE_S};

impl DriveCycle {
    /// Parse a cycle CSV. Errors name the line (1-based) and what is wrong.
    pub fn parse_csv(name: &str, text: &str) -> Result<DriveCycle, (usize, String)> {
        let mut lines = strip_bom(text)
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (hl, header) = lines.next().ok_or((
            1,
            "empty cycle file: expected a header `time_s,speed_mps`".to_string(),
        ))?;
        let cols: Vec<&str> = header.split(',').map(|c| c.trim()).collect();
        let find = |c: &str| cols.iter().position(|x| *x == c);
        let (Some(it), Some(iv)) = (find("time_s"), find("speed_mps")) else {
            return Err((
                hl + 1,
                format!(
                    "header `{}` lacks the columns `time_s` and `speed_mps` (SI units: s and m/s)",
                    header.trim()
                ),
            ));
        };
        let mut time_s = Vec::new();
        let mut speed_mps = Vec::new();
        for (ln, line) in lines {
            let fields: Vec<&str> = line.split(',').map(|c| c.trim()).collect();
            let get = |i: usize, what: &str| -> Result<f64, (usize, String)> {
                let f = fields
                    .get(i)
                    .ok_or((ln + 1, format!("missing `{what}` value")))?;
                let v: f64 = f
                    .parse()
                    .map_err(|_| (ln + 1, format!("`{what}` = `{f}` is not a number")))?;
                if !v.is_finite() {
                    return Err((ln + 1, format!("`{what}` = `{f}` is not finite")));
                }
                Ok(v)
            };
            let t = get(it, "time_s")?;
            let v = get(iv, "speed_mps")?;
            if t > MAX_CYCLE_S {
                return Err((
                    ln + 1,
                    format!("time_s = {t} is beyond the longest cycle allowed, {MAX_CYCLE_S} s"),
                ));
            }
            if !(0.0..=100.0).contains(&v) {
                return Err((ln + 1, format!("speed_mps = {v} is outside [0, 100] m/s")));
            }
            match time_s.last() {
                None if t != 0.0 => {
                    return Err((
                        ln + 1,
                        format!("the first sample must be at time_s = 0, not {t}"),
                    ))
                }
                Some(&prev) if t <= prev => {
                    return Err((
                        ln + 1,
                        format!("time_s = {t} does not increase (previous sample at {prev} s)"),
                    ))
                }
                _ => {}
            }
            time_s.push(t);
            speed_mps.push(v);
        }
        if time_s.len() < 2 {
            return Err((hl + 1, "a cycle needs at least two samples".to_string()));
        }
        Ok(DriveCycle {
            name: name.to_string(),
            time_s,
            speed_mps,
        })
    }
}
