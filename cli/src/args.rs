//! Value checks of command-line options, run by clap at parse time: a bad value is refused
//! before anything runs, with the allowed range in the message (exit 2).

/// A finite number >= 0 (seconds, simulated times that may be zero).
pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("{s} is not allowed: a finite number >= 0")),
    }
}

/// A finite number > 0 (an averaging time, a sampling interval, a kernel width).
pub fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("{s} is not allowed: a finite number > 0")),
    }
}

/// An integer >= 1 (steps, tiles, time blocks).
pub fn count(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("{s} is not allowed: an integer >= 1")),
    }
}

/// The largest ensemble: a billion replicas (each is a file name checked on start).
pub const MAX_REPLICAS: u64 = 1_000_000_000;

/// An integer in 1..=MAX_REPLICAS.
pub fn replicas(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if (1..=MAX_REPLICAS).contains(&n) => Ok(n),
        _ => Err(format!(
            "{s} is not allowed: an integer in 1..={MAX_REPLICAS}"
        )),
    }
}

/// A tile factor in 1..=1000 (copies per axis).
pub fn tile(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if (1..=1000).contains(&n) => Ok(n),
        _ => Err(format!("{s} is not allowed: an integer in 1..=1000")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nonsense_values_are_refused_with_the_range() {
        assert!(non_negative("nan").unwrap_err().contains(">= 0"));
        assert!(non_negative("-1").is_err() && non_negative("0").is_ok());
        assert!(positive("0").unwrap_err().contains("> 0"));
        assert!(positive("inf").is_err() && positive("0.5").is_ok());
        assert!(count("0").unwrap_err().contains(">= 1"));
        assert!(replicas("99999999999").unwrap_err().contains("1..="));
        assert!(tile("0").is_err() && tile("3").is_ok());
    }
}
