//! Tests of the core's arx.rs, moved out of its inline module with their assertions.

use selftune_core::{
    ArxOrders, ArxParameters, ConfigError, InputOrders, OperatingPoint, ParameterName,
};

#[test]
fn orders_reject_zero() {
    assert_eq!(
        ArxOrders::new(1, 1, 0),
        Err(ConfigError::ZeroOrder { field: "nk" })
    );
    assert!(OperatingPoint::new(f64::NAN, 0.0).is_err());
}

#[test]
fn nc_zero_is_arx_and_nc_is_capped() {
    let arx = ArxOrders::new(3, 2, 2).unwrap().with_constant(true);
    let same = ArxOrders::armax(3, 2, 0, 2).unwrap().with_constant(true);
    assert_eq!(arx, same);
    assert_eq!(arx.n_parameters(), arx.n_regressors());
    let o = ArxOrders::armax(3, 2, 32, 2).unwrap().with_constant(true);
    assert_eq!(o.n_parameters(), 3 + 2 + 32 + 1);
    assert_eq!(o.n_regressors(), 3 + 2 + 1);
    assert_eq!(o.arx_part(), arx);
    assert_eq!(o.parameter_name(5), ParameterName::C(1));
    assert_eq!(o.parameter_name(36), ParameterName::C(32));
    assert_eq!(o.parameter_name(37), ParameterName::Bias);
    assert_eq!(
        ArxOrders::armax(3, 2, 33, 2),
        Err(ConfigError::OrderTooLarge {
            field: "nc",
            max: 32
        })
    );
    // the zero-order checks come first, as for ARX
    assert_eq!(
        ArxOrders::armax(0, 2, 33, 2),
        Err(ConfigError::ZeroOrder { field: "na" })
    );
}

/// The control laws copy the orders with every model (`ArxParameters`):
/// the MISO fields must not make that copy much dearer than the five
/// words it was (a 168-byte layout cost the GMV law 56 instructions per call).
#[test]
fn orders_stay_small_to_copy() {
    assert!(core::mem::size_of::<ArxOrders>() <= 56);
}

#[test]
fn miso_names_ranges_and_siso_equivalence() {
    let io = [
        InputOrders::new(2, 1),
        InputOrders::new(0, 4),
        InputOrders::new(1, 0),
    ];
    let o = ArxOrders::miso(2, &io, 1).unwrap().with_constant(true);
    assert_eq!(
        (o.n_parameters(), o.n_regressors()),
        (2 + 3 + 1 + 1, 2 + 3 + 1)
    );
    assert_eq!(
        (o.b_range(0), o.b_range(1), o.b_range(2)),
        (2..4, 4..4, 4..5)
    );
    assert_eq!((o.c_range(), o.bias_index()), (5..6, Some(6)));
    // nk = 4 with nb = 0 does not lengthen the history
    assert_eq!(o.first_complete_sample(), 2);
    let names: Vec<_> = (0..7)
        .map(|i| {
            o.parameter_name(i)
                .labelled(&["u", "w", "torque"])
                .to_string()
        })
        .collect();
    assert_eq!(
        names,
        ["a1", "a2", "b0_u", "b1_u", "b0_torque", "c1", "bias"]
    );
    let plain: Vec<_> = (0..7).map(|i| o.parameter_name(i).to_string()).collect();
    assert_eq!(plain, ["a1", "a2", "b0_u1", "b1_u1", "b0_u3", "c1", "bias"]);
    // a name list shorter than the inputs falls back to the default
    assert_eq!(o.parameter_name(4).labelled(&["u"]).to_string(), "b0_u3");
    // one input: the SISO orders, names and rules
    let one = ArxOrders::miso(4, &[InputOrders::new(5, 1)], 0).unwrap();
    assert_eq!(one, ArxOrders::new(4, 5, 1).unwrap());
    assert_eq!(one.parameter_name(4), ParameterName::B(0));
    assert_eq!(
        ArxOrders::miso(4, &[InputOrders::new(5, 0)], 0),
        Err(ConfigError::ZeroOrder { field: "nk" })
    );
    assert_eq!(
        ArxOrders::from_lists(4, &[0], &[1], 0),
        Err(ConfigError::ZeroOrder { field: "nb" })
    );
    let p = ArxParameters::new(o, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]).unwrap();
    assert_eq!(
        (p.b(), p.b_of(1), p.b_of(2)),
        (&[3.0, 4.0][..], &[][..], &[5.0][..])
    );
    assert_eq!((p.c(), p.bias()), (&[6.0][..], Some(7.0)));
}
