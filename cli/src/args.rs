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

/// A relative margin in (0, 1) (`study equivalence --margin`: 0.02 is 2 %).
pub fn relative_margin(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x < 1.0 => Ok(x),
        _ => Err(format!(
            "{s} is not allowed: a fraction in (0, 1), e.g. 0.02 for 2 %"
        )),
    }
}

/// An integer >= 1 (steps, tiles, time blocks).
pub fn count(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("{s} is not allowed: an integer >= 1")),
    }
}

/// The largest ensemble: 100 000 replicas (each is a run, a file name checked on start and a
/// block of sums; the engine refuses a stored part of more).
pub const MAX_REPLICAS: u64 = grains::cg::accumulator::MAX_REPLICAS;

/// The most steps one run may take or reach: 2^53 (simulated time stays exact in f64; the
/// engine refuses a state beyond it).
pub const MAX_STEPS: u64 = grains::state_check::MAX_STEP;

/// The most worker threads: 1024 (more than any node has cores; each thread has its stack).
pub const MAX_THREADS: usize = 1024;

/// The most time blocks of a single run (the engine refuses a stored header of more).
pub const MAX_TIME_BLOCKS: u64 = grains::cg::accumulator::MAX_TIME_BLOCKS;

/// The most files `--frames` or `--dump` may write in one run without `--force`.
pub const MAX_OUTPUT_FILES: u64 = 10_000;

/// A step count in 0..=MAX_STEPS (0: the state as it is, e.g. an `--init` file's world).
pub fn steps(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if n <= MAX_STEPS => Ok(n),
        _ => Err(format!(
            "{s} is not allowed: an integer in 0..=2^53 ({MAX_STEPS})"
        )),
    }
}

/// A thread count in 1..=MAX_THREADS.
pub fn threads(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (1..=MAX_THREADS).contains(&n) => Ok(n),
        _ => Err(format!(
            "{s} is not allowed: an integer in 1..={MAX_THREADS}"
        )),
    }
}

/// A time-block count in 1..=MAX_TIME_BLOCKS.
pub fn time_blocks(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if (1..=MAX_TIME_BLOCKS).contains(&n) => Ok(n),
        _ => Err(format!(
            "{s} is not allowed: an integer in 1..={MAX_TIME_BLOCKS}"
        )),
    }
}

/// An integer in 1..=MAX_REPLICAS.
pub fn replicas(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if (1..=MAX_REPLICAS).contains(&n) => Ok(n),
        _ => Err(format!(
            "{s} is not allowed: an integer in 1..={MAX_REPLICAS}"
        )),
    }
}

/// The longest interval between progress lines off a terminal: one day.
pub const MAX_LOG_EVERY: u64 = 86_400;

/// Seconds between progress lines in a batch log, in 1..=MAX_LOG_EVERY.
pub fn log_every(s: &str) -> Result<u64, String> {
    match s.parse::<u64>() {
        Ok(n) if (1..=MAX_LOG_EVERY).contains(&n) => Ok(n),
        _ => Err(format!(
            "{s} is not allowed: an integer number of seconds in 1..={MAX_LOG_EVERY}"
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

/// A coarse-graining kernel's name: box, gaussian or lucy.
pub fn kernel(s: &str) -> Result<grains::cg::kernel::KernelShape, String> {
    grains::cg::kernel::KernelShape::parse(s)
        .map_err(|_| format!("{s} is not allowed: a kernel name, box, gaussian or lucy"))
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
        assert!(steps("18446744073709551615").unwrap_err().contains("2^53"));
        assert!(steps("9007199254740992").is_ok() && steps("9007199254740993").is_err());
        assert!(threads("3000").unwrap_err().contains("1..=1024"));
        assert!(replicas("1000000000").is_err() && replicas("100000").is_ok());
        assert!(log_every("0").unwrap_err().contains("1..=86400"));
        assert!(log_every("86401").is_err() && log_every("1.5").is_err());
        assert!(log_every("1").is_ok() && log_every("86400").is_ok());
    }
}
