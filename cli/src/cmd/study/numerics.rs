//! `grains study numerics-compare --case NAME --quick A.acc --paper B.acc`: two accumulators of
//! one case of the quick plan, averaged alike under two numerics, compared as the report's
//! "Quick against paper numerics" section compares them (bulk values over the cells both
//! keep, jackknife errors, Holm's test). For choosing a cheaper numerics profile: any two
//! numerics can be put on either side.

use crate::error::{CliError, CliResult};
use grains_study::reproduce::numerics_check::compare_all;
use grains_study::reproduce::{cases, Profile};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct NumericsArgs {
    /// A case of the quick plan (incline-17.5, intruder-19.5, silo-20, ...).
    #[arg(long)]
    pub case: String,
    /// The accumulator under the numerics being tested.
    #[arg(long)]
    pub quick: PathBuf,
    /// The reference accumulator (e.g. golden/paper-numerics/CASE.acc).
    #[arg(long)]
    pub paper: PathBuf,
}

pub fn run(a: &NumericsArgs) -> CliResult<()> {
    let case = cases(Profile::Quick)
        .into_iter()
        .find(|c| c.name == a.case)
        .ok_or_else(|| {
            CliError::BadInput(format!(
                "invalid --case = {}: allowed a case of the quick plan (incline-13.5 … silo-30)",
                a.case
            ))
        })?;
    let (quick, paper) = (
        crate::files::read_accumulator(&a.quick)?,
        crate::files::read_accumulator(&a.paper)?,
    );
    let n = compare_all(&[(&case, &quick, &paper)], &Profile::Quick.filters());
    if let Some((_, why)) = n.skipped.first() {
        return Err(CliError::BadInput(format!("{}: {why}", a.case)));
    }
    println!("quantity   tested               reference            z       Holm-adjusted p");
    for (r, adj) in n.rows.iter().zip(&n.joint.adjusted) {
        println!(
            "{:<10} {:>9.4} ± {:<8.4} {:>9.4} ± {:<8.4} {:+7.2} {adj:.3}",
            r.quantity,
            r.quick.value,
            r.quick.error,
            r.paper.value,
            r.paper.error,
            r.z()
        );
    }
    println!("{}", n.summary());
    Ok(())
}
