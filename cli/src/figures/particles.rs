//! `grains render CKPT --out FILE.svg|png [--color speed|id|kind]`: the paper's Fig. 1 for any
//! checkpoint (drawn by `figures::snapshot`).

use crate::error::{CliError, CliResult};
use crate::figures::save_as;
use crate::figures::snapshot::{Snapshot, COLORS};
use grains::{SceneKind, World};
use std::path::Path;

pub fn render(scene: SceneKind, world: &World, color: &str, out: &Path) -> CliResult<()> {
    if !COLORS.contains(&color) {
        return Err(CliError::BadInput(format!(
            "invalid --color = {color}: allowed speed | id | kind"
        )));
    }
    let fig = Snapshot {
        world,
        scene,
        color: color.to_string(),
        note: String::new(),
        view: None,
    };
    save_as(&fig, out)
}
