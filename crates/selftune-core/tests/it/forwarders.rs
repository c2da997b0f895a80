//! Every method of every trait is passed on by the forwarding impls for
//! `&mut T` and `Box<T>` (`forward_controller!`, and the `forward!` macros
//! of estimator.rs and plant.rs, which list the forwarded signatures in
//! `forward_methods!` calls): a provided method the forwarder omits
//! would silently fall back to the trait's default for a boxed or borrowed
//! controller. The behavioural test in controller.rs checks today's methods
//! one by one; this one reads the sources, so it also catches a method
//! added to a trait later without its forward.

/// The sources with every comment line dropped (doc comments hold braces
/// and `fn` in examples).
fn code(src: &str) -> String {
    src.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The names of the `fn`s declared directly in the brace block that
/// follows the first occurrence of `header` in `src`.
fn methods_after(src: &str, header: &str) -> Vec<String> {
    let src = code(src);
    let start = src
        .find(header)
        .unwrap_or_else(|| panic!("`{header}` not found"));
    let rest = &src[start..];
    let open = rest.find('{').expect("a block after the header");
    let (mut depth, mut end) = (0usize, None);
    for (i, ch) in rest[open..].char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    end = Some(open + i);
                    break;
                }
            }
            _ => {}
        }
    }
    let block = &rest[open + 1..end.expect("the block closes")];
    // only the block's own items: lines at its first indentation level; the
    // signatures listed in a `forward_methods! { … }` call count as the
    // block's own (the macro expands each into a forwarding `fn`)
    let mut names: Vec<String> = Vec::new();
    let mut depth = 0usize;
    let mut macro_close: Option<String> = None;
    for line in block.lines() {
        let t = line.trim_start();
        if depth == 0 && t.ends_with("forward_methods! {") {
            macro_close = Some(format!("{}}}", &line[..line.len() - t.len()]));
            continue;
        }
        if macro_close.as_deref() == Some(line) {
            macro_close = None;
            continue;
        }
        if depth == 0 {
            if let Some(sig) = t.strip_prefix("fn ") {
                let end = sig
                    .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .unwrap_or(sig.len());
                names.push(sig[..end].to_string());
            }
        }
        depth += line.matches('{').count();
        depth -= line.matches('}').count();
    }
    names.sort();
    names
}

fn check(src: &str, traits: &[(&str, &str)]) {
    for (trait_header, forward_header) in traits {
        let declared = methods_after(src, trait_header);
        let forwarded = methods_after(src, forward_header);
        assert!(!declared.is_empty(), "no methods found in `{trait_header}`");
        assert_eq!(
            declared, forwarded,
            "`{forward_header}` does not forward exactly the methods of `{trait_header}`"
        );
    }
}

#[test]
fn the_forwarders_pass_on_every_method_of_every_trait() {
    check(
        include_str!("../../src/controller.rs"),
        &[("pub trait Controller<", "Controller<T> for $ptr")],
    );
    check(
        include_str!("../../src/estimator.rs"),
        &[
            ("pub trait Estimator<", "Estimator<T> for $ptr"),
            ("pub trait Covariance<", "Covariance<T> for $ptr"),
            ("pub trait Forgetting<", "Forgetting<T> for $ptr"),
            ("pub trait Freeze<", "Freeze<T> for $ptr"),
            (
                "pub trait InputOutputEstimator<",
                "InputOutputEstimator<T> for $ptr",
            ),
        ],
    );
    check(
        include_str!("../../src/plant.rs"),
        &[
            ("pub trait Plant<", "Plant<T> for $ptr"),
            ("pub trait Exogenous<", "Exogenous<T> for $ptr"),
            ("pub trait IntegrationStep<", "IntegrationStep<T> for $ptr"),
            ("pub trait SteadyState<", "SteadyState<T> for $ptr"),
        ],
    );
}
