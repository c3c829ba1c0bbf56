//! The `--set` keys come from one table (`grains::scene::settings`): docs/scenes.md's key list
//! is a copy of it, every key's current value parses back to the same spec, and a wrong value
//! names the key and what it takes.

use grains::scene::settings::{markdown_table, parameter, Setting, PARAMETERS};
use grains::{SceneKind, SceneSpec};
use std::path::Path;

#[test]
fn docs_scenes_md_lists_exactly_the_tables_keys() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/scenes.md");
    let text = std::fs::read_to_string(path).unwrap();
    let begin = text.find("<!-- set-keys:begin").expect("the begin marker");
    let body_start = begin + text[begin..].find("-->\n").unwrap() + 4;
    let end = text.find("<!-- set-keys:end -->").expect("the end marker");
    assert_eq!(
        &text[body_start..end],
        markdown_table(),
        "docs/scenes.md's --set key list differs from grains::scene::settings (paste \
         markdown_table()'s output between the markers)"
    );
}

#[test]
fn every_keys_value_parses_back_to_the_same_spec() {
    for kind in SceneKind::ALL {
        let spec = SceneSpec::builtin(kind.name()).unwrap();
        let mut seen = 0;
        for p in PARAMETERS {
            let Some(text) = p.current(&spec) else {
                continue;
            };
            seen += 1;
            let setting = Setting::parse(p.key, &text).unwrap();
            assert_eq!(setting.key(), p.key);
            assert_eq!(setting.value_text(), text, "{}: {}", kind.name(), p.key);
            let mut again = spec.clone();
            again.apply(setting).unwrap();
            assert_eq!(
                again,
                spec,
                "{}: --set {}={text} changed the spec",
                kind.name(),
                p.key
            );
        }
        assert!(seen >= 17, "{}: only {seen} keys", kind.name());
    }
}

#[test]
fn a_typed_setting_and_its_text_set_the_same_value() {
    let mut typed = SceneSpec::builtin("intruder").unwrap();
    let mut text = typed.clone();
    typed.apply(Setting::Theta(17.25)).unwrap();
    typed.apply(Setting::BaseSeed(Some(7))).unwrap();
    text.set("theta", "17.25").unwrap();
    text.set("base_seed", "7").unwrap();
    assert_eq!(typed, text);
    assert_eq!(typed.geometry.incline().unwrap().theta, 17.25);
    assert_eq!(typed.geometry.incline().unwrap().base_seed, Some(7));
}

#[test]
fn bad_keys_and_values_are_named_with_what_they_take() {
    let mut spec = SceneSpec::builtin("silo").unwrap();
    let e = spec.set("thetta", "1").unwrap_err().to_string();
    assert!(e.contains("thetta") && e.contains("theta"), "{e}");
    let e = spec.set("n", "many").unwrap_err().to_string();
    assert!(
        e.contains("n") && e.contains(parameter("n").unwrap().allowed),
        "{e}"
    );
    let e = spec.set("theta", "10").unwrap_err().to_string();
    assert!(e.contains("silo has no parameter theta"), "{e}");
    let e = spec.apply(Setting::Orifice(1e9)).unwrap_err().to_string();
    assert!(e.contains("orifice"), "{e}");
    assert_eq!(
        spec,
        SceneSpec::builtin("silo").unwrap(),
        "a refused key set nothing"
    );
}

/// Every numeric key, set far out of any range (negative, huge, not a number), is refused by
/// the validation with a message that names the key, and leaves the spec as it was.
#[test]
fn every_key_out_of_range_is_refused_naming_it() {
    let bools_and_names = ["scheme", "dt_guard", "clamp_attractive"];
    // Keys whose whole type is a valid value (any seed is a seed).
    let any_value = ["seed", "base_seed"];
    let mut lax = Vec::new();
    for kind in SceneKind::ALL {
        let spec = SceneSpec::builtin(kind.name()).unwrap();
        for p in PARAMETERS {
            if p.current(&spec).is_none() && p.key != "base_seed" {
                continue;
            }
            if bools_and_names.contains(&p.key) || any_value.contains(&p.key) {
                continue;
            }
            let mut refused = 0;
            for bad in ["-1", "1e300", "NaN", "0"] {
                let mut s = spec.clone();
                if let Err(e) = s.set(p.key, bad) {
                    let e = e.to_string();
                    assert!(
                        e.contains(p.key),
                        "{}: --set {}={bad}: {e}",
                        kind.name(),
                        p.key
                    );
                    assert_eq!(s, spec, "a refused value set nothing");
                    refused += 1;
                }
            }
            if refused < 2 {
                lax.push(format!("{}: {}", kind.name(), p.key));
            }
        }
    }
    assert!(lax.is_empty(), "keys that take absurd values: {lax:?}");
}
