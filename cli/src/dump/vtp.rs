//! One dump as VTK XML PolyData (`particles-STEP.vtp`: every grain a vertex, its data as point
//! arrays) and the collection of a run's dumps (`particles.pvd`), laid out so that both ParaView
//! (VTK's vtkXMLPolyDataReader) and OVITO (its ParaView VTP particle importer) read them:
//! - the points array is named `Points` (OVITO takes it as the particles' `Position`), `id`
//!   becomes OVITO's `Particle Identifier`, `type` (1 mobile, 2 fixed, the LAMMPS types) its
//!   `Particle Type` and `radius` its `Radius`;
//! - integer arrays are Int32 or Int64 (OVITO reads no UInt8);
//! - the TIME field data comes after the piece (OVITO's format detection stops at any element
//!   before the first `<Piece>`; VTK finds field data anywhere in the dataset element).
//!
//! Arrays are ASCII, base64 binary (each array a UInt64 byte count, then its little-endian
//! values: the exact bits) or zlib-compressed binary (VTK's vtkZLibDataCompressor layout).

use super::{rows, Row};
use crate::error::{io_failure, CliResult};
use grains::World;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// How a VTP file's arrays are encoded (`--vtp-encoding`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum VtpEncoding {
    /// Text, one tuple per line (the largest; readable by eye).
    Ascii,
    /// base64 of the little-endian values (the exact f64 bits); ParaView and OVITO read it.
    Binary,
    /// base64 of zlib-compressed values (the smallest); ParaView reads it, OVITO 3.17 does not.
    Zlib,
}

impl VtpEncoding {
    /// The option's value naming this encoding (`--vtp-encoding NAME`).
    pub fn name(self) -> &'static str {
        match self {
            VtpEncoding::Ascii => "ascii",
            VtpEncoding::Binary => "binary",
            VtpEncoding::Zlib => "zlib",
        }
    }
}

/// The uncompressed size of a zlib block (VTK's default): large arrays are compressed in blocks
/// of this many bytes, each with its compressed size in the array's header.
const ZLIB_BLOCK: usize = 1 << 15;

/// A value type of a VTK data array.
trait VtkScalar: Copy {
    const TYPE: &'static str;
    fn push_text(self, s: &mut String);
    fn push_le(self, bytes: &mut Vec<u8>);
}

/// `VtkScalar` for a number type, written as VTK type `$vtk` (text: its Rust `Debug` form,
/// the shortest that reads back to the same value).
macro_rules! vtk_scalar {
    ($t:ty, $vtk:literal) => {
        impl VtkScalar for $t {
            const TYPE: &'static str = $vtk;
            fn push_text(self, s: &mut String) {
                let _ = write!(s, "{self:?}");
            }
            fn push_le(self, bytes: &mut Vec<u8>) {
                bytes.extend_from_slice(&self.to_le_bytes());
            }
        }
    };
}
vtk_scalar!(f64, "Float64");
vtk_scalar!(i64, "Int64");
vtk_scalar!(i32, "Int32");

/// Appends one `<DataArray>`: `shape` is its `NumberOfComponents="…"` (or, for field data,
/// `NumberOfTuples="…"`), `width` the values per line of the ASCII form.
fn data_array<T: VtkScalar>(
    s: &mut String,
    encoding: VtpEncoding,
    name: &str,
    shape: &str,
    width: usize,
    values: &[T],
) {
    let format = if encoding == VtpEncoding::Ascii {
        "ascii"
    } else {
        "binary"
    };
    let _ = write!(
        s,
        "<DataArray type=\"{}\" Name=\"{name}\" {shape} format=\"{format}\">",
        T::TYPE
    );
    let mut raw = Vec::new();
    match encoding {
        VtpEncoding::Ascii => {
            s.push('\n');
            for tuple in values.chunks(width) {
                for (k, v) in tuple.iter().enumerate() {
                    if k > 0 {
                        s.push(' ');
                    }
                    v.push_text(s);
                }
                s.push('\n');
            }
        }
        VtpEncoding::Binary => {
            raw.extend_from_slice(&(std::mem::size_of_val(values) as u64).to_le_bytes());
            values.iter().for_each(|v| v.push_le(&mut raw));
            s.push_str(&crate::base64::encode(&raw));
        }
        VtpEncoding::Zlib => {
            values.iter().for_each(|v| v.push_le(&mut raw));
            s.push_str(&zlib_blocks(&raw));
        }
    }
    s.push_str("</DataArray>\n");
}

/// vtkZLibDataCompressor's layout: a header of UInt64s (block count, block size, size of the
/// last block if partial else 0, then each block's compressed size), base64-encoded on its
/// own, then the compressed blocks, base64-encoded together.
fn zlib_blocks(raw: &[u8]) -> String {
    let blocks: Vec<Vec<u8>> = raw
        .chunks(ZLIB_BLOCK)
        .map(|block| {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(block).expect("writing to memory");
            z.finish().expect("writing to memory")
        })
        .collect();
    let mut header: Vec<u8> = Vec::new();
    for word in [blocks.len(), ZLIB_BLOCK, raw.len() % ZLIB_BLOCK]
        .into_iter()
        .chain(blocks.iter().map(Vec::len))
    {
        header.extend_from_slice(&(word as u64).to_le_bytes());
    }
    crate::base64::encode(&header) + &crate::base64::encode(&blocks.concat())
}

/// One dump: the grains as vertices with their point arrays, the simulated time as field data.
pub fn vtp(world: &World, encoding: VtpEncoding) -> String {
    let rows: Vec<Row> = rows(world).collect();
    let n = rows.len();
    let mut s = String::with_capacity(
        n * if encoding == VtpEncoding::Ascii {
            200
        } else {
            100
        },
    );
    let compressor = if encoding == VtpEncoding::Zlib {
        " compressor=\"vtkZLibDataCompressor\""
    } else {
        ""
    };
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\"{compressor}>\n<PolyData>\n\
         <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\">\n<Points>\n"
    );
    let vector = "NumberOfComponents=\"3\"";
    let scalar = "NumberOfComponents=\"1\"";
    let column = |f: &dyn Fn(&Row) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    let points: Vec<f64> = rows.iter().flat_map(|r| [r.x, r.y, 0.0]).collect();
    data_array(&mut s, encoding, "Points", vector, 3, &points);
    s.push_str("</Points>\n<PointData Scalars=\"speed\" Vectors=\"velocity\">\n");
    let ids: Vec<i64> = rows.iter().map(|r| r.id as i64).collect();
    data_array(&mut s, encoding, "id", scalar, 1, &ids);
    let types: Vec<i32> = rows.iter().map(|r| 1 + i32::from(r.fixed)).collect();
    data_array(&mut s, encoding, "type", scalar, 1, &types);
    data_array(
        &mut s,
        encoding,
        "radius",
        scalar,
        1,
        &column(&|r| r.radius),
    );
    let velocity: Vec<f64> = rows.iter().flat_map(|r| [r.vx, r.vy, 0.0]).collect();
    data_array(&mut s, encoding, "velocity", vector, 3, &velocity);
    data_array(&mut s, encoding, "omega", scalar, 1, &column(&|r| r.omega));
    let fixed: Vec<i32> = rows.iter().map(|r| i32::from(r.fixed)).collect();
    data_array(&mut s, encoding, "fixed", scalar, 1, &fixed);
    data_array(&mut s, encoding, "speed", scalar, 1, &column(&|r| r.speed));
    s.push_str("</PointData>\n<Verts>\n");
    // Int32 cell arrays (a quarter of a binary frame less than Int64; 2^31 grains is far off).
    let connectivity: Vec<i32> = (0..n as i32).collect();
    data_array(&mut s, encoding, "connectivity", scalar, 1, &connectivity);
    let offsets: Vec<i32> = (1..=n as i32).collect();
    data_array(&mut s, encoding, "offsets", scalar, 1, &offsets);
    s.push_str("</Verts>\n</Piece>\n<FieldData>\n");
    data_array(
        &mut s,
        encoding,
        "TIME",
        "NumberOfTuples=\"1\"",
        1,
        &[world.time()],
    );
    s.push_str("</FieldData>\n</PolyData>\n</VTKFile>\n");
    s
}

/// The steps of the `particles-STEP.vtp` files in `dir`, sorted.
pub fn steps_in(dir: &Path) -> CliResult<Vec<u64>> {
    let mut steps: Vec<u64> = std::fs::read_dir(dir)
        .map_err(|e| io_failure(dir, e))?
        .filter_map(|entry| {
            let name = entry.ok()?.file_name().into_string().ok()?;
            name.strip_prefix("particles-")?
                .strip_suffix(".vtp")?
                .parse()
                .ok()
        })
        .collect();
    steps.sort_unstable();
    Ok(steps)
}

/// The collection (ParaView's and OVITO's time series) of the VTP files at `steps` (sorted),
/// each at its simulated time (step × dt: the timestep is fixed for a run and its resumptions).
pub fn pvd(steps: &[u64], dt: f64) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for &step in steps {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{:?}\" part=\"0\" file=\"{}\"/>",
            step as f64 * dt,
            super::file_name(step, super::DumpFormat::Vtp)
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read as _;

    /// The bytes of every array of a VTP file, by name, decoded as a reader would (base64, the
    /// UInt64 header, zlib blocks).
    fn decoded_arrays(text: &str) -> Vec<(String, Vec<u8>)> {
        let zlib = text.contains("vtkZLibDataCompressor");
        text.split("<DataArray ")
            .skip(1)
            .map(|a| {
                let name = a
                    .split("Name=\"")
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap();
                let body = a
                    .split_once('>')
                    .unwrap()
                    .1
                    .split("</DataArray>")
                    .next()
                    .unwrap();
                let bytes = if zlib {
                    // The header's length is known from its first word: base64 of 8 (3 + n) bytes.
                    let words = |b: &[u8]| -> Vec<usize> {
                        b.chunks(8)
                            .map(|w| u64::from_le_bytes(w.try_into().unwrap()) as usize)
                            .collect()
                    };
                    let first = crate::base64::decode(&body[..12]);
                    let blocks = words(&first[..8])[0];
                    let header_len = (8 * (3 + blocks)).div_ceil(3) * 4;
                    let header = words(&crate::base64::decode(&body[..header_len]));
                    let data = crate::base64::decode(&body[header_len..]);
                    let mut out = Vec::new();
                    let mut at = 0;
                    for &size in &header[3..] {
                        flate2::read::ZlibDecoder::new(&data[at..at + size])
                            .read_to_end(&mut out)
                            .unwrap();
                        at += size;
                    }
                    assert_eq!(at, data.len());
                    out
                } else {
                    let raw = crate::base64::decode(body);
                    let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
                    assert_eq!(
                        len,
                        raw.len() - 8,
                        "{name}: the header gives the byte count"
                    );
                    raw[8..].to_vec()
                };
                (name.to_string(), bytes)
            })
            .collect()
    }

    fn f64s(b: &[u8]) -> Vec<f64> {
        b.chunks(8)
            .map(|w| f64::from_le_bytes(w.try_into().unwrap()))
            .collect()
    }

    /// The shipped steady incline at 17.5° (1520 grains, every one moving and spinning), tiled
    /// `copies` times in x.
    fn flowing(copies: u32) -> World {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../golden/steady/quick/incline-17.5.ckpt");
        let ck = crate::files::read_checkpoint(&path).unwrap();
        let w = World::restore(&ck).unwrap();
        w.tiled(&ck.spec, copies).unwrap().1
    }

    /// Binary and zlib arrays decode to exactly the f64 bits and integers of the state.
    #[test]
    fn binary_and_zlib_arrays_decode_to_the_exact_values_written() {
        let w = flowing(1);
        let p = w.particles();
        for encoding in [VtpEncoding::Binary, VtpEncoding::Zlib] {
            let arrays = decoded_arrays(&vtp(&w, encoding));
            let get = |n: &str| &arrays.iter().find(|(name, _)| name == n).unwrap().1;
            let points = f64s(get("Points"));
            let velocity = f64s(get("velocity"));
            let (radius, omega) = (f64s(get("radius")), f64s(get("omega")));
            assert_eq!(points.len(), 3 * p.len());
            for k in 0..p.len() {
                let b = &p.bodies[k];
                let x = w.domain().wrap_x(b.pos.x);
                assert_eq!(points[3 * k].to_bits(), x.to_bits(), "{encoding:?} x {k}");
                assert_eq!(points[3 * k + 1].to_bits(), b.pos.y.to_bits());
                assert_eq!(velocity[3 * k].to_bits(), b.vel.x.to_bits());
                assert_eq!(velocity[3 * k + 1].to_bits(), b.vel.y.to_bits());
                assert_eq!(radius[k].to_bits(), b.radius.to_bits());
                assert_eq!(omega[k].to_bits(), b.omega.to_bits());
                let id = i64::from_le_bytes(get("id")[8 * k..8 * k + 8].try_into().unwrap());
                assert_eq!(id, i64::from(p.ids[k]) + 1, "ids count from 1");
                let ty = i32::from_le_bytes(get("type")[4 * k..4 * k + 4].try_into().unwrap());
                assert_eq!(ty, 1 + i32::from(p.is_fixed(k)));
            }
            assert_eq!(f64s(get("TIME")), vec![w.time()]);
            assert!(omega.iter().filter(|w| **w != 0.0).count() > p.len() / 2);
        }
    }

    /// A zlib array longer than one block is split into VTK's 32 KiB blocks, and decodes whole.
    #[test]
    fn zlib_arrays_longer_than_a_block_are_split_into_blocks() {
        let raw: Vec<u8> = (0..(2 * ZLIB_BLOCK + 100) as u32)
            .map(|k| (k * 7 % 251) as u8)
            .collect();
        let text = format!(
            "<VTKFile compressor=\"vtkZLibDataCompressor\"><DataArray Name=\"a\">{}</DataArray>",
            zlib_blocks(&raw)
        );
        let header = crate::base64::decode(&text.split('>').nth(2).unwrap()[..64]);
        assert_eq!(u64::from_le_bytes(header[..8].try_into().unwrap()), 3);
        assert_eq!(u64::from_le_bytes(header[16..24].try_into().unwrap()), 100);
        assert_eq!(decoded_arrays(&text)[0].1, raw);
    }

    /// The sizes of one frame of a flowing 3040 grains in each encoding (printed:
    /// `--nocapture`): binary is smaller than text, zlib smaller than binary.
    #[test]
    fn a_frame_of_3040_grains_is_smaller_in_binary_and_smaller_still_in_zlib() {
        let w = flowing(2);
        let size = |e| vtp(&w, e).len();
        let (ascii, binary, zlib) = (
            size(VtpEncoding::Ascii),
            size(VtpEncoding::Binary),
            size(VtpEncoding::Zlib),
        );
        println!(
            "VTP frame of {} grains: ascii {ascii} B, binary {binary} B, zlib {zlib} B",
            w.particles().len()
        );
        assert!(binary < ascii && zlib < binary, "{ascii} {binary} {zlib}");
    }
}
