//! `grains fields`: an accumulator to fields.csv (one row per cell, every field with its error)
//! and fields.vti (VTK XML ImageData with the same fields as cell data, for ParaView, plus
//! velocity as a vector and stress as a tensor). Fields of any kernel but the box at spacing
//! = w say which: a first line `# kernel=NAME cg_width=W spacing=S` in the CSV, a FieldData
//! block in the VTI (the default's files are as they always were, so existing readers and
//! digests hold).

use crate::error::CliResult;
use crate::files;
use grains::cg::fields::{Fields, F, FIELD_NAMES, NF};
use grains::cg::filters::{keep_mask, FilterOptions};
use grains::cg::kernel::Kernel;
use grains::cg::Accumulator;
use grains::SceneSpec;
use std::fmt::Write;
use std::path::Path;

/// `grains fields`: the fields of every block of `acc` and the cells `opts` keep, written to
/// `out`.
pub fn write(acc: &Accumulator, opts: &FilterOptions, out: &Path) -> CliResult<Fields> {
    let spec = SceneSpec::from_toml(&acc.header.spec_toml)?;
    let fields = Fields::from_accumulator(acc, spec.material.density);
    let keep = keep_mask(&fields, &spec, opts);
    write_fields(&fields, &keep, &acc.header.kernel, out)?;
    Ok(fields)
}

/// Fields and a keep mask as they are (a reproduction writes what its analysis used: the
/// steady blocks' fields and the cells it kept).
pub fn write_fields(fields: &Fields, keep: &[bool], kernel: &Kernel, out: &Path) -> CliResult<()> {
    let note = kernel_note(kernel, fields.grid.dy);
    files::create_dir(out)?;
    files::write_atomic(
        &out.join("fields.csv"),
        csv(fields, keep, note.as_deref()).as_bytes(),
    )?;
    files::write_atomic(
        &out.join("fields.vti"),
        vti(fields, keep, note.as_deref()).as_bytes(),
    )
}

/// `kernel=NAME cg_width=W spacing=S`, for any kernel but the box at spacing = w (None).
pub fn kernel_note(kernel: &Kernel, spacing: f64) -> Option<String> {
    (*kernel != Kernel::box_of(spacing)).then(|| {
        format!(
            "kernel={} cg_width={:?} spacing={spacing:?}",
            kernel.shape.name(),
            kernel.width
        )
    })
}

fn csv(f: &Fields, keep: &[bool], note: Option<&str>) -> String {
    let mut s = match note {
        Some(note) => format!("# {note}\n"),
        None => String::new(),
    };
    s.push_str("x,y,samples,keep");
    for name in FIELD_NAMES {
        let _ = write!(s, ",{name},{name}_err");
    }
    s.push('\n');
    let g = &f.grid;
    for (c, &kept) in keep.iter().enumerate() {
        let (x, y) = g.center(c as u32 % g.nx, c as u32 / g.nx);
        let _ = write!(s, "{x:?},{y:?},{},{}", f.samples, u8::from(kept));
        for k in 0..NF {
            let _ = write!(s, ",{:?},{:?}", f.value[c * NF + k], f.error[c * NF + k]);
        }
        s.push('\n');
    }
    s
}

fn vti(f: &Fields, keep: &[bool], note: Option<&str>) -> String {
    let g = &f.grid;
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        s,
        r#"<VTKFile type="ImageData" version="0.1" byte_order="LittleEndian">"#
    );
    let _ = writeln!(
        s,
        r#"<ImageData WholeExtent="0 {} 0 {} 0 0" Origin="0 {:?} 0" Spacing="{:?} {:?} 1">"#,
        g.nx,
        g.ny,
        g.y0,
        g.dx(),
        g.dy
    );
    if let Some(note) = note {
        let _ = writeln!(
            s,
            r#"<FieldData><Array type="String" Name="coarse_graining" NumberOfTuples="1" format="ascii">{}</Array></FieldData>"#,
            note.bytes()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .join(" ")
                + " 0"
        );
    }
    let _ = writeln!(s, r#"<Piece Extent="0 {} 0 {} 0 0"><CellData>"#, g.nx, g.ny);
    // Binary (base64) arrays: VTK's ASCII parser stops at a "nan" token, and masked or
    // error-less cells are NaN. Each array is a UInt32 byte count, then little-endian f64s.
    let mut array = |name: &str, components: usize, values: &mut dyn Iterator<Item = f64>| {
        let data: Vec<u8> = values.flat_map(f64::to_le_bytes).collect();
        let mut bytes = (data.len() as u32).to_le_bytes().to_vec();
        bytes.extend_from_slice(&data);
        let _ = writeln!(
            s,
            r#"<DataArray type="Float64" Name="{name}" NumberOfComponents="{components}" format="binary">{}</DataArray>"#,
            crate::base64::encode(&bytes)
        );
    };
    let value = |c: usize, k: F| f.value[c * NF + k as usize];
    array("keep", 1, &mut keep.iter().map(|&k| f64::from(u8::from(k))));
    // Velocity as a 3-vector and stress as a 3×3 tensor (row-major, z row and column 0), so
    // ParaView's glyphs, stream tracers and tensor filters take them without a Calculator.
    array(
        "velocity",
        3,
        &mut (0..g.cells()).flat_map(|c| [value(c, F::Vx), value(c, F::Vy), 0.0]),
    );
    array(
        "stress",
        9,
        &mut (0..g.cells()).flat_map(|c| {
            let (xx, xy, yx, yy) = (
                value(c, F::Sxx),
                value(c, F::Sxy),
                value(c, F::Syx),
                value(c, F::Syy),
            );
            [xx, xy, 0.0, yx, yy, 0.0, 0.0, 0.0, 0.0]
        }),
    );
    for (k, name) in FIELD_NAMES.iter().enumerate() {
        array(name, 1, &mut (0..g.cells()).map(|c| f.value[c * NF + k]));
        array(
            &format!("{name}_err"),
            1,
            &mut (0..g.cells()).map(|c| f.error[c * NF + k]),
        );
    }
    let _ = writeln!(s, "</CellData></Piece></ImageData></VTKFile>");
    s
}
