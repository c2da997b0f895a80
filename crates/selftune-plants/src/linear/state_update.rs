//! The state update `x ← Φ x + Γ u`, unrolled for small orders: in place
//! ([`update`]) or from one state into another ([`update_into`]).

/// `x ← Φ x + Γ u` for row-major `Φ` (`n×n`) and `Γ` (`n`), `n = x.len()`.
#[inline]
pub(crate) fn update(phi: &[f64], gamma: &[f64], x: &mut [f64], u: f64) {
    match x.len() {
        1 => fixed::<1>(phi, gamma, x, u),
        2 => fixed::<2>(phi, gamma, x, u),
        3 => fixed::<3>(phi, gamma, x, u),
        4 => fixed::<4>(phi, gamma, x, u),
        5 => fixed::<5>(phi, gamma, x, u),
        6 => fixed::<6>(phi, gamma, x, u),
        _ => dynamic(phi, gamma, x, u),
    }
}

#[inline(always)]
fn fixed<const N: usize>(phi: &[f64], gamma: &[f64], x: &mut [f64], u: f64) {
    let (Ok(xa), Some(phi), Some(gamma)) = (
        <&mut [f64; N]>::try_from(x),
        phi.get(..N * N),
        gamma.get(..N),
    ) else {
        unreachable!("the plant sizes Φ, Γ and x by its order")
    };
    let old = *xa;
    for i in 0..N {
        let row = &phi[i * N..i * N + N];
        let mut s = gamma[i] * u;
        for j in 0..N {
            s += row[j] * old[j];
        }
        xa[i] = s;
    }
}

fn dynamic(phi: &[f64], gamma: &[f64], x: &mut [f64], u: f64) {
    let n = x.len();
    // The old state on the stack: orders above MAX_ORDER are refused at construction.
    let mut old = [0.0; super::MAX_ORDER];
    let old = &mut old[..n];
    old.copy_from_slice(x);
    mul(phi, gamma, old, x, u);
}

fn mul(phi: &[f64], gamma: &[f64], old: &[f64], x: &mut [f64], u: f64) {
    let n = old.len();
    for (i, xi) in x.iter_mut().enumerate() {
        let row = &phi[i * n..(i + 1) * n];
        *xi = gamma[i] * u + row.iter().zip(old).map(|(p, v)| p * v).sum::<f64>();
    }
}

/// `out ← Φ x + Γ u` for row-major `Φ` (`n×n`) and `Γ` (`n`), `n = x.len() = out.len()`.
#[inline]
pub(crate) fn update_into(phi: &[f64], gamma: &[f64], x: &[f64], out: &mut [f64], u: f64) {
    match x.len() {
        1 => fixed_into::<1>(phi, gamma, x, out, u),
        2 => fixed_into::<2>(phi, gamma, x, out, u),
        3 => fixed_into::<3>(phi, gamma, x, out, u),
        4 => fixed_into::<4>(phi, gamma, x, out, u),
        5 => fixed_into::<5>(phi, gamma, x, out, u),
        6 => fixed_into::<6>(phi, gamma, x, out, u),
        _ => mul(phi, gamma, x, out, u),
    }
}

#[inline(always)]
fn fixed_into<const N: usize>(phi: &[f64], gamma: &[f64], x: &[f64], out: &mut [f64], u: f64) {
    let (Ok(xa), Ok(oa), Some(phi), Some(gamma)) = (
        <&[f64; N]>::try_from(x),
        <&mut [f64; N]>::try_from(out),
        phi.get(..N * N),
        gamma.get(..N),
    ) else {
        unreachable!("the plant sizes Φ, Γ and both states by its order")
    };
    for i in 0..N {
        let row = &phi[i * N..i * N + N];
        let mut s = gamma[i] * u;
        for j in 0..N {
            s += row[j] * xa[j];
        }
        oa[i] = s;
    }
}
