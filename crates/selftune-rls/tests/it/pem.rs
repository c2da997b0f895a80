//! scratch
use selftune_rls::oe::OeOrders;
use selftune_rls::pem::{self, PemOptions};

#[test]
fn scratch() {
    let u: Vec<f64> = (0..300)
        .map(|t| if (t * 7919) % 17 < 8 { 1.0 } else { -1.0 })
        .collect();
    let mut y = vec![0.0; 300];
    for t in 2..300 {
        y[t] = 0.7 * y[t - 1] + 0.5 * u[t - 1] + 0.2 * u[t - 2];
    }
    let opts = PemOptions::default().initial_parameters(&[0.1, 0.0, 0.3]);
    let fit = pem::fit_oe(&OeOrders::siso(2, 1, 1).unwrap(), &[&u], &y, &opts).unwrap();
    println!("{fit:?}");
    let fit = pem::fit_oe(
        &OeOrders::siso(2, 1, 1).unwrap(),
        &[&u],
        &y,
        &PemOptions::default(),
    )
    .unwrap();
    println!("{fit:?}");
}
