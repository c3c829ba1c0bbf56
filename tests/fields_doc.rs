//! docs/fields.md documents every column of fields.csv, in the order `grains fields` writes
//! them (`x, y, samples, keep`, then each of `FIELD_NAMES` followed by its `_err`), so the
//! reference page and the output cannot drift apart.

use grains::cg::fields::FIELD_NAMES;

#[test]
fn docs_fields_md_lists_every_column_in_output_order() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/fields.md");
    let text = std::fs::read_to_string(path).unwrap();
    let table = text
        .split("## Columns")
        .nth(1)
        .expect("docs/fields.md has a Columns section");
    // The table's first cells: | `name` | … |
    let documented: Vec<&str> = table
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split('`').next())
        .collect();
    let mut written = vec!["x", "y", "samples", "keep"];
    written.extend(FIELD_NAMES);
    assert_eq!(documented, written);
    // Every field is said to come with its error.
    assert!(table.contains("`NAME_err`"));
}
