//! `selftune identify`: offline ARX identification from logged data, in the
//! manner of MATLAB's `recursiveARX` used from a shell, with one input or
//! several (`--u u1,u2 --nb 2,3 --nk 1,0`: `nb` and `nk` per input, one value
//! for all; the estimation is the library's [`selftune_rls::offline`]).
//!
//! The regressor's history before the first sample is zero. The recursive
//! methods write one row per sample (the estimate after that sample and its
//! a-priori error); `batch` fits once on the rows with a complete regressor
//! (`t ≥ max(na, nk + nb − 1)`) and writes the constant estimate with each
//! row's residual.
//!
//! The data are checked before anything is fitted: duplicated column names,
//! `--out` equal to `--data`, options the method does not use, orders above
//! [`MAX_ORDER`] and fewer complete rows than parameters are refused.
//!
//! Identifiability has one rule for every method, the library's
//! ([`selftune_rls::batch::numerical_rank`]): the regressor matrix Φ of the
//! complete rows, each column scaled to unit norm, is rank deficient when it
//! has singular values at or below `max(N, n)·ε·σ_max` (numpy's and LAPACK's
//! tolerance). `batch` refuses such data, naming the rank and the singular
//! values; the recursive methods, whose prior P₀ keeps the unexcited
//! directions where they started, warn with the same figures. Full-rank data
//! are fitted; how well they excite the model is a warning, never a refusal,
//! by the project's one measure ([`selftune_kernels::persistent_excitation`], the same as
//! the regulator's `POORLY_EXCITED` flag): the Frobenius condition number
//! `κ_F = 1/m` of the scaled information matrix `S = (ΦD)ᵀ(ΦD)`, with the
//! exact `κ₂(S) = κ₂(ΦD)²` ([`selftune_rls::excitation`]) beside it as a
//! cross-check (`κ₂ ≤ κ_F ≤ n·κ₂`). Above `1/DEFAULT_THRESHOLD = 10⁴` every
//! method warns: the least-excited direction's estimate has a variance
//! `κ_F`-fold that of the best one. `--allow-poor-excitation` is accepted for
//! one more version and has no effect. The
//! fit figures are left out when the output has no variance; the simulation
//! starts from the measured outputs before the first complete row (as
//! MATLAB's `compare` starts from the data). The residuals are validated as
//! MATLAB's `resid` does (whiteness and independence from the input, 99 %
//! bounds); `--resid FILE` writes the correlations.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::resid;
use selftune_kernels::persistent_excitation::DEFAULT_THRESHOLD;
use selftune_rls::residuals::{self, Validation};
use selftune_rls::validation::{
    excitation_of_record, nrmse_fit, predictions_of_record, Excitation,
};
use selftune_sim::scenario::MAX_ORDER;

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, ValueEnum};
use selftune_control::analysis;
use selftune_core::{ArxOrders, ArxParameters};
use selftune_rls::offline::{self, Identified};
use selftune_sim::scenario::{
    build_estimator, parameter_names, ArmaxEstimatorSection, EstimatorMethod, EstimatorSection,
    KalmanSection, NgradSection, Prior, RlsSection, UdSection, WindowSection,
};

/// The identification method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Recursive least squares with exponential forgetting.
    Rls,
    /// Bierman's UD-factorized RLS.
    Ud,
    /// Kalman-filter estimation (random-walk parameters).
    Kalman,
    /// Normalized gradient.
    Ngrad,
    /// Finite-history least squares over the last `--window-length` samples.
    Window,
    /// Batch least squares (one fit on all complete rows).
    Batch,
    /// Extended least squares for an ARMAX model (needs `--nc`).
    Els,
    /// Recursive maximum likelihood for an ARMAX model (needs `--nc`).
    Rml,
}

/// Arguments of `selftune identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// The logged data: a CSV with a header.
    #[arg(long)]
    pub data: PathBuf,
    /// The input columns' names, comma-separated: one (`u`) or several
    /// (`u1,u2`, a MISO model; the first is the manipulated input).
    #[arg(long, default_value = "u", value_delimiter = ',', num_args = 1..)]
    pub u: Vec<String>,
    /// The output column's name.
    #[arg(long, default_value = "y")]
    pub y: String,
    /// The number of poles, 1 ≤ na ≤ 32 (the scenarios' limit).
    #[arg(long, value_parser = order)]
    pub na: usize,
    /// The number of B coefficients per input, comma-separated (one value
    /// applies to every input), 1 ≤ nb ≤ 32; with several inputs nb = 0
    /// leaves an input out.
    #[arg(long, value_parser = lag_order, value_delimiter = ',', num_args = 1..)]
    pub nb: Vec<usize>,
    /// The input delay in samples per input, comma-separated (one value
    /// applies to every input; default 1 for each), 1 ≤ nk ≤ 32; with
    /// several inputs nk = 0 (a measured input acting at once) is allowed.
    #[arg(long, value_parser = lag_order, value_delimiter = ',', num_args = 1..)]
    pub nk: Vec<usize>,
    /// The method.
    #[arg(long, value_enum, default_value_t = Method::Rls)]
    pub method: Method,
    /// The order of the noise polynomial C, 1 ≤ nc ≤ 32 (els, rml only).
    #[arg(long)]
    pub nc: Option<usize>,
    // The defaults below are `selftune_rls::defaults` (MATLAB's values).
    /// The forgetting factor λ ∈ (0, 1] (rls, ud, els, rml); default 1.
    #[arg(long)]
    pub forgetting_factor: Option<f64>,
    /// P₀ = α·I (rls, ud, kalman, els, rml); default 1e4. For window: a fixed
    /// regularizing prior P₀ = α·I (default none).
    #[arg(long)]
    pub p0: Option<f64>,
    /// The parameters' random-walk variance R1 (kalman); default 0.1.
    #[arg(long)]
    pub r1: Option<f64>,
    /// The measurement variance R2 (kalman); default 1.
    #[arg(long)]
    pub r2: Option<f64>,
    /// The adaptation gain γ ∈ (0, 2) (ngrad); default 1.
    #[arg(long)]
    pub gain: Option<f64>,
    /// The normalization bias (ngrad); default f64::EPSILON.
    #[arg(long)]
    pub normalization_bias: Option<f64>,
    /// The window length L in samples, at least the number of parameters + 1
    /// (window); default 200.
    #[arg(long)]
    pub window_length: Option<usize>,
    /// Add a constant term `bias` to the model.
    #[arg(long)]
    pub constant: bool,
    /// No effect, kept for one version (deprecated): poorly exciting data
    /// are fitted with a warning, and only numerically rank-deficient data
    /// are refused.
    #[arg(long)]
    pub allow_poor_excitation: bool,
    /// The output CSV: one row per sample, `k,a1…,b0…[,c1…][,bias],error`
    /// (written whole, replacing an existing file; never the --data file).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the residual analysis (autocorrelation of the residuals,
    /// their cross-correlation with the input, the 99 % bound) to this CSV.
    #[arg(long)]
    pub resid: Option<PathBuf>,
}

/// An `nb` or `nk` entry: a whole number from 0 to [`MAX_ORDER`] (the
/// model's rules, `nb, nk ≥ 1` for one input, apply when the orders are formed).
fn lag_order(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n <= MAX_ORDER => Ok(n),
        _ => Err(format!(
            "`{s}` is out of range: from 1 to {MAX_ORDER} (0 only with several inputs)"
        )),
    }
}

/// A model order: a whole number from 1 to [`MAX_ORDER`].
fn order(s: &str) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number"))?;
    if n == 0 || n > MAX_ORDER {
        return Err(format!("{n} is out of range: from 1 to {MAX_ORDER}"));
    }
    Ok(n)
}

/// The methods' options: the flag, whether it was given, and the methods
/// that use it. A new method adds itself to the lists of the options it
/// takes (and a new option adds a row).
fn method_options(args: &IdentifyArgs) -> [(&'static str, bool, &'static [Method]); 8] {
    use Method::*;
    [
        (
            "--forgetting-factor",
            args.forgetting_factor.is_some(),
            &[Rls, Ud, Els, Rml],
        ),
        (
            "--p0",
            args.p0.is_some(),
            &[Rls, Ud, Kalman, Window, Els, Rml],
        ),
        ("--nc", args.nc.is_some(), &[Els, Rml]),
        ("--r1", args.r1.is_some(), &[Kalman]),
        ("--r2", args.r2.is_some(), &[Kalman]),
        ("--gain", args.gain.is_some(), &[Ngrad]),
        (
            "--normalization-bias",
            args.normalization_bias.is_some(),
            &[Ngrad],
        ),
        (
            "--allow-poor-excitation",
            args.allow_poor_excitation,
            &[Batch],
        ),
    ]
}

/// The method's name as on the command line.
fn method_name(m: Method) -> String {
    m.to_possible_value()
        .map_or_else(|| format!("{m:?}"), |v| v.get_name().to_string())
}

/// Refuses an option the chosen method does not use.
fn check_options(args: &IdentifyArgs) -> Result<()> {
    for (flag, given, methods) in method_options(args) {
        if given && !methods.contains(&args.method) {
            let users: Vec<String> = methods.iter().map(|&m| method_name(m)).collect();
            bail!(
                "{flag} does not apply to --method {} (it is an option of {})",
                method_name(args.method),
                users.join(", ")
            );
        }
    }
    Ok(())
}

/// `path` made absolute with its folder resolved (the file itself need not exist).
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let name = path.file_name()?;
    let dir = match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d.canonicalize().ok()?,
        None => std::env::current_dir().ok()?,
    };
    Some(dir.join(name))
}

/// Refuses an output that would overwrite the data.
fn check_outputs(data: &Path, outs: &[&Path]) -> Result<()> {
    let data_r = resolved(data);
    for (i, out) in outs.iter().enumerate() {
        if data_r.is_some() && resolved(out) == data_r {
            bail!(
                "{} is the --data file: choose another output, the data would be overwritten",
                out.display()
            );
        }
        if outs[..i].iter().any(|o| resolved(o) == resolved(out)) {
            bail!("--out and --resid are the same file {}", out.display());
        }
    }
    Ok(())
}

/// Reads the input columns `u_names` and the output column `y` of a CSV;
/// errors name the line and the column.
fn read_record(path: &Path, u_names: &[&str], y_name: &str) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
    let file = File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let name = path.display().to_string();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(file);
    let headers = reader
        .headers()
        .map_err(|e| anyhow!("{name}: line 1: cannot read the header: {e}"))?
        .clone();
    let find = |col: &str| -> Result<usize> {
        let count = headers.iter().filter(|h| *h == col).count();
        if count > 1 {
            bail!("{name}: line 1: the column `{col}` appears {count} times in the header; rename the copies");
        }
        headers.iter().position(|h| h == col).ok_or_else(|| {
            anyhow!(
                "{name}: line 1: no column `{col}` in the header (found: {})",
                headers.iter().collect::<Vec<_>>().join(", ")
            )
        })
    };
    let iu = u_names
        .iter()
        .map(|n| find(n))
        .collect::<Result<Vec<_>>>()?;
    let iy = find(y_name)?;
    let (mut u, mut y) = (vec![Vec::new(); u_names.len()], Vec::new());
    for record in reader.records() {
        let record = record.map_err(|e| match e.position() {
            Some(p) => anyhow!("{name}: line {}: {}", p.line(), e.kind_message()),
            None => anyhow!("{name}: {e}"),
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let cell = |i: usize, col: &str| -> Result<f64> {
            let text = record.get(i).unwrap_or("");
            let v: f64 = text.parse().map_err(|_| {
                anyhow!(
                    "{name}: line {line}, column {} (`{col}`): `{text}` is not a number",
                    i + 1
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{name}: line {line}, column {} (`{col}`): `{text}` is not finite",
                    i + 1
                );
            }
            Ok(v)
        };
        for ((col, &i), name) in u.iter_mut().zip(&iu).zip(u_names) {
            col.push(cell(i, name)?);
        }
        y.push(cell(iy, y_name)?);
    }
    if y.is_empty() {
        bail!("{name}: no data rows");
    }
    Ok((u, y))
}

trait KindMessage {
    fn kind_message(&self) -> String;
}

impl KindMessage for csv::Error {
    fn kind_message(&self) -> String {
        match self.kind() {
            csv::ErrorKind::UnequalLengths {
                expected_len, len, ..
            } => format!("{len} fields, the header has {expected_len}"),
            csv::ErrorKind::Utf8 { .. } => "the row is not valid UTF-8".into(),
            _ => self
                .to_string()
                .lines()
                .next()
                .unwrap_or("malformed row")
                .to_string(),
        }
    }
}

/// Identifies a model of `orders` from the inputs `u` (one column per
/// input) and `y` (the library's [`offline`] functions).
pub fn identify(
    args: &IdentifyArgs,
    orders: ArxOrders,
    u: &[&[f64]],
    y: &[f64],
) -> Result<Identified> {
    if args.window_length.is_some() && args.method != Method::Window {
        bail!("--window-length applies only to --method window");
    }
    let Some(method) = estimator_method(args, orders) else {
        return offline::batch(orders, u, y).map_err(|e| anyhow!("{e}"));
    };
    // The estimator needs the regressor's length and nc only: for several
    // inputs the section stands for one input of Σ nb coefficients.
    let section = EstimatorSection {
        na: orders.na(),
        nb: orders.nb_total(),
        nk: orders.nk().max(1),
        constant: orders.has_constant(),
        theta0: None,
        method,
    };
    let n = orders.n_parameters();
    let est = build_estimator(&section, n, &Prior::default()).map_err(|e| anyhow!("{e}"))?;
    offline::recursive(est, orders, u, y).map_err(|e| anyhow!("{e}"))
}

/// The scenario estimator section a recursive `--method` stands for, with
/// its flags (`None` for `batch`).
fn estimator_method(args: &IdentifyArgs, orders: ArxOrders) -> Option<EstimatorMethod> {
    Some(match args.method {
        Method::Rls => EstimatorMethod::Rls(RlsSection {
            forgetting_factor: args.forgetting_factor,
            p0: args.p0,
            ..RlsSection::default()
        }),
        Method::Ud => EstimatorMethod::Ud(UdSection {
            forgetting_factor: args.forgetting_factor,
            p0: args.p0,
            ..UdSection::default()
        }),
        Method::Kalman => EstimatorMethod::Kalman(KalmanSection {
            p0: args.p0,
            r1: args.r1,
            r2: args.r2,
            ..KalmanSection::default()
        }),
        Method::Ngrad => EstimatorMethod::Ngrad(NgradSection {
            gain: args.gain,
            normalization_bias: args.normalization_bias,
            ..NgradSection::default()
        }),
        Method::Window => EstimatorMethod::Window(WindowSection {
            window_length: args.window_length,
            p0: args.p0,
            ..WindowSection::default()
        }),
        Method::Els => EstimatorMethod::Els(ArmaxEstimatorSection {
            nc: orders.nc(),
            forgetting_factor: args.forgetting_factor,
            p0: args.p0,
            ..ArmaxEstimatorSection::default()
        }),
        Method::Rml => EstimatorMethod::Rml(ArmaxEstimatorSection {
            nc: orders.nc(),
            forgetting_factor: args.forgetting_factor,
            p0: args.p0,
            ..ArmaxEstimatorSection::default()
        }),
        Method::Batch => return None,
    })
}

fn format_roots(roots: &[analysis::Root]) -> String {
    if roots.is_empty() {
        return "none".into();
    }
    roots
        .iter()
        .map(|r| {
            if r.im.abs() < 1e-12 {
                format!("{:.5}", r.re)
            } else {
                format!("{:.5}{:+.5}j (|z| = {:.5})", r.re, r.im, r.modulus())
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Runs `selftune identify`.
pub fn run(args: IdentifyArgs) -> Result<()> {
    check_options(&args)?;
    let orders = model_orders(&args)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::default_out("identify").with_extension("csv"));
    let mut outs = vec![out.as_path()];
    outs.extend(args.resid.as_deref());
    check_outputs(&args.data, &outs)?;
    let u_names: Vec<&str> = args.u.iter().map(String::as_str).collect();
    let (columns, y) = read_record(&args.data, &u_names, &args.y)?;
    let inputs: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
    check_enough_rows(&args, orders, y.len())?;
    // the excitation of the ARX part of the regressor (the residuals an
    // ARMAX estimator adds are not data)
    let exc = excitation_of_record(orders.arx_part(), &inputs, &y)?;
    let model_name = arx_name(orders);
    if !exc.rank.is_full() && args.method == Method::Batch {
        bail!(
            "{}: the data do not excite {model_name} in every direction (rank deficient): {} \
             (is the input constant, or too slow for nb = {}?)",
            args.data.display(),
            exc.rank_statement(),
            orders.nb_total()
        );
    }
    if args.allow_poor_excitation {
        eprintln!(
            "warning: --allow-poor-excitation has no effect and will be removed in the next \
             version: poorly exciting data are fitted with a warning, and only rank-deficient \
             data are refused"
        );
    }
    let result = identify(&args, orders, &inputs, &y)?;
    let last = result.theta.last().cloned().unwrap_or_default();
    let from = orders.first_complete_sample();
    let (one, sim) = predictions_of_record(orders, &last, &inputs, &y);
    let u = inputs[0];
    let residuals: Vec<f64> = y[from..]
        .iter()
        .zip(&one[from..])
        .map(|(a, b)| a - b)
        .collect();
    let validation = residuals::analyse(&residuals, &u[from..], residuals::MAX_LAG);
    let names: Vec<String> = if orders.is_siso() {
        parameter_names(orders)
    } else {
        (0..orders.n_parameters())
            .map(|i| orders.parameter_name(i).labelled(&u_names).to_string())
            .collect()
    };
    write_outputs(&args, &out, &names, &result, validation.as_ref())?;
    say_model(&args, orders, &last, &names, y.len(), &out);
    say_excitation(&args, &exc, &model_name);
    say_fit(&y[from..], &one[from..], &sim[from..], from);
    match first_input_model(orders, &last) {
        Some((o, theta)) => {
            let model = ArxParameters::new(o, &theta).map_err(|e| anyhow!("{e}"))?;
            say_structure(&model, validation.as_ref());
        }
        None => say!("  poles, zeros: not computed (the first input has nb = 0 or nk = 0)"),
    }
    Ok(())
}

/// The model's orders from the flags (`--nc` is required by the ARMAX
/// methods and ignored by the others; one `--nb` or `--nk` value applies to
/// every input, `--nk` is 1 for each by default).
fn model_orders(args: &IdentifyArgs) -> Result<ArxOrders> {
    let nc = match (args.method, args.nc) {
        (Method::Els | Method::Rml, Some(nc)) if nc >= 1 => nc,
        (Method::Els | Method::Rml, _) => bail!(
            "--method {} estimates an ARMAX model and needs --nc N (1 ≤ N ≤ {})",
            method_name(args.method),
            ArxOrders::MAX_NC
        ),
        _ => 0,
    };
    let m = args.u.len();
    let per_input = |flag: &str, v: &[usize], default: usize| -> Result<Vec<usize>> {
        match v.len() {
            0 => Ok(vec![default; m]),
            1 => Ok(vec![v[0]; m]),
            n if n == m => Ok(v.to_vec()),
            n => bail!("{flag} has {n} values for {m} inputs (--u): give one, or one per input"),
        }
    };
    if args.nb.is_empty() {
        bail!("--nb is required (one value, or one per input)");
    }
    let nb = per_input("--nb", &args.nb, 1)?;
    let nk = per_input("--nk", &args.nk, 1)?;
    let orders = if m == 1 {
        for (flag, v) in [("--nb", nb[0]), ("--nk", nk[0])] {
            if v == 0 {
                bail!("{flag} 0: with one input it must be from 1 to {MAX_ORDER}");
            }
        }
        ArxOrders::armax(args.na, nb[0], nc, nk[0])
    } else {
        if args.method == Method::Batch && nc > 0 {
            bail!("--method batch fits ARX models only");
        }
        ArxOrders::from_lists(args.na, &nb, &nk, nc)
    };
    Ok(orders
        .map_err(|e| anyhow!("{e}"))?
        .with_constant(args.constant))
}

/// `ARX(na, nb, nk)`, with several inputs `ARX(na, [nb…], [nk…])`.
fn arx_name(orders: ArxOrders) -> String {
    if orders.is_siso() {
        return format!("ARX({}, {}, {})", orders.na(), orders.nb(), orders.nk());
    }
    let list = |f: &dyn Fn(usize) -> usize| {
        (0..orders.n_inputs())
            .map(|i| f(i).to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "ARX({}, [{}], [{}])",
        orders.na(),
        list(&|i| orders.nb_of(i)),
        list(&|i| orders.nk_of(i))
    )
}

/// The single-input model of A and the first input's B (the poles, and the
/// zeros from u): the orders themselves with one input; `None` when the
/// first input has no coefficient or no delay.
fn first_input_model(orders: ArxOrders, theta: &[f64]) -> Option<(ArxOrders, Vec<f64>)> {
    if orders.is_siso() {
        return Some((orders, theta.to_vec()));
    }
    let (nb, nk) = (orders.nb_of(0), orders.nk_of(0));
    let o = ArxOrders::new(orders.na(), nb, nk).ok()?;
    let mut t = theta[..orders.na()].to_vec();
    t.extend_from_slice(&theta[orders.b_range(0)]);
    Some((o, t))
}

/// At least as many complete regressor rows as parameters.
fn check_enough_rows(args: &IdentifyArgs, orders: ArxOrders, rows: usize) -> Result<()> {
    let from = orders.first_complete_sample();
    let n = orders.n_parameters();
    let complete = rows.saturating_sub(from);
    if complete < n {
        bail!(
            "{}: {rows} rows give {complete} complete regressor rows (from sample {from}), fewer \
             than the {n} parameters of {}{}: the data cannot determine the model",
            args.data.display(),
            arx_name(orders),
            if orders.has_constant() {
                " with a constant"
            } else {
                ""
            }
        );
    }
    Ok(())
}

/// The estimates file and (with `--resid`) the residual analysis, each
/// whole or not at all.
fn write_outputs(
    args: &IdentifyArgs,
    out: &Path,
    names: &[String],
    result: &Identified,
    validation: Option<&Validation>,
) -> Result<()> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::output::ensure_dir(dir)?;
    }
    crate::atomic::write_file(out, |tmp| write_rows(tmp, out, names, result))?;
    if let Some(path) = &args.resid {
        let v = validation.ok_or_else(|| {
            anyhow!(
                "{}: the residuals or the input have no variance: their correlations are undefined",
                path.display()
            )
        })?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            crate::output::ensure_dir(dir)?;
        }
        crate::atomic::write_file(path, |tmp| resid::write_csv(v, tmp, path))?;
    }
    Ok(())
}

/// The model line and its polynomials (one `B` per input).
fn say_model(
    args: &IdentifyArgs,
    orders: ArxOrders,
    theta: &[f64],
    names: &[String],
    rows: usize,
    out: &Path,
) {
    let name = if orders.nc() == 0 {
        arx_name(orders)
    } else if orders.is_siso() {
        format!(
            "ARMAX({}, {}, {}, {})",
            orders.na(),
            orders.nb(),
            orders.nc(),
            orders.nk()
        )
    } else {
        arx_name(orders).replacen("ARX(", "ARMAX(", 1) + &format!(" with nc = {}", orders.nc())
    };
    say!(
        "{name} by {} on {rows} samples → {}",
        method_name(args.method),
        out.display()
    );
    let terms = |range: std::ops::Range<usize>| {
        names[range.clone()]
            .iter()
            .zip(&theta[range])
            .map(|(n, v)| format!("{n} = {v:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    say!("  A(q⁻¹): {}", terms(orders.a_range()));
    for i in 0..orders.n_inputs() {
        let label = if orders.is_siso() {
            String::new()
        } else {
            format!(" of {}", args.u[i])
        };
        say!("  B(q⁻¹){label}: {}", terms(orders.b_range(i)));
    }
    if orders.nc() > 0 {
        say!("  C(q⁻¹): {}", terms(orders.c_range()));
    }
    if let Some(i) = orders.bias_index() {
        say!("  bias = {:.6}", theta[i]);
    }
}

/// The excitation and identifiability lines, and their warnings.
fn say_excitation(args: &IdentifyArgs, exc: &Excitation, model_name: &str) {
    let limit = 1.0 / DEFAULT_THRESHOLD;
    let (kappa_f, kappa) = (exc.frobenius_condition(), exc.kappa);
    let poor = exc.is_poor();
    say!(
        "  excitation: condition number of the scaled information matrix ΦᵀΦ {kappa_f:.3e} \
         (κ_F = ‖S‖_F‖S⁻¹‖_F; {} {limit:e}; exact κ₂ {kappa:.3e})",
        if poor { "poor: above" } else { "good: at most" }
    );
    say!("  identifiability: {}", exc.rank_statement());
    if !exc.rank.is_full() {
        eprintln!(
            "warning: {}: the data do not excite {model_name} in every direction: {}; the \
             estimates keep their prior there",
            args.data.display(),
            exc.rank_statement()
        );
    } else if poor {
        eprintln!(
            "warning: {}: the data excite {model_name} poorly (condition number {kappa_f:.3e} \
             above {limit:e}): the least-excited direction's estimate has about {kappa_f:.1e} \
             times the variance of the best one",
            args.data.display()
        );
    }
}

/// The NRMSE fits of the one-step prediction and the simulation.
fn say_fit(y: &[f64], one: &[f64], sim: &[f64], from: usize) {
    let fit1 = nrmse_fit(y, one);
    let fits = nrmse_fit(y, sim);
    let fmt_fit = |f: Option<f64>| match f {
        Some(f) if f.is_finite() => format!("{f:.2} %"),
        Some(_) => "— (diverges)".into(),
        None => "undefined".into(),
    };
    if fit1.is_none() {
        say!("  fit (NRMSE): undefined (the output has no variance after sample {from})");
    } else {
        say!(
            "  fit (NRMSE): one-step prediction {}, simulation {} (started from the measured \
             outputs before sample {from})",
            fmt_fit(fit1),
            fmt_fit(fits)
        );
    }
}

/// The poles, zeros, noise roots and the residual analysis.
fn say_structure(model: &ArxParameters<'_, f64>, validation: Option<&Validation>) {
    match analysis::poles(model) {
        Ok(p) => say!("  poles: {}", format_roots(&p)),
        Err(e) => say!("  poles: not computed ({e})"),
    }
    match analysis::zeros(model) {
        Ok(z) => say!("  zeros: {}", format_roots(&z)),
        Err(e) => say!("  zeros: not computed ({e})"),
    }
    if model.orders().nc() > 0 {
        say!("  {}", noise_roots(model.c()));
    }
    match validation {
        Some(v) => {
            for line in resid::report(v) {
                say!("{line}");
            }
        }
        None => say!("  residuals: not analysed (the residuals or the input have no variance)"),
    }
}

/// The output rows: `k, θ̂ after sample k, error`.
fn write_rows(tmp: &Path, out: &Path, names: &[String], result: &Identified) -> Result<()> {
    let ctx = || format!("writing {}", out.display());
    let mut w = csv::Writer::from_path(tmp).with_context(ctx)?;
    let mut header = vec!["k".to_string()];
    header.extend(names.iter().cloned());
    header.push("error".into());
    w.write_record(&header).with_context(ctx)?;
    for (k, (theta, e)) in result.theta.iter().zip(&result.error).enumerate() {
        let mut row = vec![k.to_string()];
        row.extend(theta.iter().map(|v| v.to_string()));
        row.push(e.to_string());
        w.write_record(&row).with_context(ctx)?;
    }
    w.flush().with_context(ctx)
}

/// Ĉ's roots and whether they lie inside the unit circle (Schur–Cohn).
fn noise_roots(c: &[f64]) -> String {
    let mut poly = vec![1.0];
    poly.extend_from_slice(c);
    let inside = selftune_kernels::schur_cohn::is_schur_stable(&poly, 1.0);
    let verdict = if inside {
        "inside the unit circle"
    } else {
        "NOT inside the unit circle: 1/C is unstable"
    };
    // The roots of zⁿᶜ C(z⁻¹) are the poles of a model whose A is C.
    let roots = ArxOrders::new(c.len(), 1, 1).ok().and_then(|o| {
        let theta = [c, &[1.0]].concat();
        let p = ArxParameters::new(o, &theta).ok()?;
        analysis::poles(&p).ok()
    });
    match roots {
        Some(r) => format!("C roots: {} ({verdict})", format_roots(&r)),
        None => format!("C roots: not computed ({verdict})"),
    }
}
