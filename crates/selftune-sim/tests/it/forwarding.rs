//! The scenario layer's enums forward every method of the traits they
//! implement (through `delegate!`): a provided method left out would make
//! a scenario's controller or estimator fall back to the trait's default
//! (a supervisor's `weight_next_update` returning `false`, a recorder
//! finding no `signal_names`) without a compile error. The test reads the
//! traits' sources in selftune-core and the enums' impls in
//! `src/scenario`, so a method added to a trait later without its forward
//! fails here too.

use std::path::{Path, PathBuf};

/// `src` without its comment lines (doc comments hold braces and `fn`).
fn code(src: &str) -> String {
    src.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The names of the `fn`s declared at the top level of the brace block
/// that follows `header` in `src`, sorted; `None` if `header` is absent.
fn methods_after(src: &str, header: &str) -> Option<Vec<String>> {
    let src = code(src);
    let rest = &src[src.find(header)?..];
    let open = rest.find('{')?;
    let mut depth = 0usize;
    let mut names = Vec::new();
    for line in rest[open..].lines() {
        if depth == 1 {
            if let Some(sig) = line.trim_start().strip_prefix("fn ") {
                let end = sig
                    .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .unwrap_or(sig.len());
                names.push(sig[..end].to_string());
            }
        }
        depth += line.matches('{').count();
        depth = depth.saturating_sub(line.matches('}').count());
        if depth == 0 {
            break;
        }
    }
    names.sort();
    Some(names)
}

/// Every `.rs` file under `dir`, recursively.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("a readable source directory") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The methods of the impl block `header`, wherever in `src/scenario` it is.
fn impl_methods(header: &str) -> Vec<String> {
    let mut files = Vec::new();
    sources(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src/scenario"),
        &mut files,
    );
    files
        .iter()
        .find_map(|f| methods_after(&std::fs::read_to_string(f).ok()?, header))
        .unwrap_or_else(|| panic!("`{header}` not found under src/scenario"))
}

#[test]
fn the_scenario_enums_forward_every_method_of_their_traits() {
    let controller = include_str!("../../../selftune-core/src/controller.rs");
    let estimator = include_str!("../../../selftune-core/src/estimator.rs");
    let cases = [
        (
            methods_after(controller, "pub trait Controller<"),
            "impl Controller for ScenarioController",
        ),
        (
            methods_after(estimator, "pub trait Estimator<"),
            "impl Estimator<f64> for ScenarioEstimator",
        ),
    ];
    for (declared, header) in cases {
        let declared = declared.expect("the trait in selftune-core");
        assert!(declared.len() > 3, "the trait's methods were not found");
        assert_eq!(
            impl_methods(header),
            declared,
            "`{header}` does not forward exactly the trait's methods"
        );
    }
}
