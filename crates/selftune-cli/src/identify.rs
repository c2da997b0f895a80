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
use selftune_rls::residuals::{self, Validation};
use selftune_rls::validation::{
    excitation_of_record, fit_report, predictions_of_record, Excitation,
};
use selftune_sim::scenario::MAX_ORDER;

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use selftune_control::analysis;
use selftune_core::{ArxOrders, ArxParameters};
use selftune_rls::offline::{self, Identified};
use selftune_sim::scenario::{
    build_estimator, parameter_names, Choice, EstimatorKind, EstimatorMethod, EstimatorSection,
    Prior,
};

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
    /// The method: `batch` (batch least squares, one fit on all complete
    /// rows) or an estimator kind of the scenarios' `[estimator]`.
    #[arg(long, default_value = "rls", value_parser = method_names())]
    pub method: String,
    /// The keys of the method's `[estimator]` kind, as flags.
    #[command(flatten)]
    pub keys: KeyFlags,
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

/// The `--method` values: every estimator kind, and `batch`.
fn method_names() -> clap::builder::PossibleValuesParser {
    let kinds = EstimatorKind::CHOICES.iter().map(|(n, _)| *n);
    clap::builder::PossibleValuesParser::new(kinds.chain(["batch"]))
}

/// The flags of the estimator kinds' keys: each key of
/// [`EstimatorKind::keys`] in kebab case (`--forgetting-factor` for
/// `forgetting_factor`), so the flags and the scenario keys are one list.
/// Every current flag is its key's kebab form: no alias is needed.
#[derive(Debug, Clone, Default)]
pub struct KeyFlags(Vec<(&'static str, String)>);

/// A key's flag.
fn flag(key: &str) -> String {
    format!("--{}", key.replace('_', "-"))
}

impl clap::FromArgMatches for KeyFlags {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        let given = EstimatorKind::all_keys()
            .into_iter()
            .filter_map(|k| Some((k, m.get_one::<String>(k)?.clone())));
        Ok(Self(given.collect()))
    }
    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl Args for KeyFlags {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        EstimatorKind::all_keys().into_iter().fold(cmd, |cmd, key| {
            let help = format!(
                "`{key}` of [estimator] (methods {})",
                EstimatorKind::taking(key).join(", ")
            );
            cmd.arg(
                clap::Arg::new(key)
                    .long(flag(key)[2..].to_string())
                    .value_name("VALUE")
                    .help(help),
            )
        })
    }
    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

/// Refuses a key the chosen method does not take (batch takes none), and
/// `--allow-poor-excitation` (batch's) for the other methods.
fn check_options(args: &IdentifyArgs) -> Result<()> {
    let kind = EstimatorKind::from_name(&args.method);
    for (key, _) in &args.keys.0 {
        if !kind.is_some_and(|k| k.keys().contains(key)) {
            bail!(
                "{} does not apply to --method {} (it is an option of {})",
                flag(key),
                args.method,
                EstimatorKind::taking(key).join(", ")
            );
        }
    }
    if args.allow_poor_excitation && kind.is_some() {
        bail!(
            "--allow-poor-excitation does not apply to --method {} (it is an option of batch)",
            args.method
        );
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
    let Some(kind) = EstimatorKind::from_name(&args.method) else {
        return offline::batch(orders, u, y).map_err(|e| anyhow!("{e}"));
    };
    let flags: Vec<(&str, &str)> = args.keys.0.iter().map(|(k, v)| (*k, v.as_str())).collect();
    let method = EstimatorMethod::from_flags(kind, &flags)
        .map_err(|e| anyhow!("{}: {}", flag(&e.key), e.message))?;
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
    let model_name = offline::arx_name(orders);
    if !exc.rank.is_full() && args.method == "batch" {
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
    say!(
        "{}",
        fit_report(&y[from..], &one[from..], &sim[from..], from)
    );
    match offline::first_input_model(orders, &last) {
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
    let given = args.keys.0.iter().find(|(k, _)| *k == "nc");
    let nc = match given.map(|(_, v)| v.trim().parse::<usize>()) {
        Some(Err(_)) => bail!(
            "--nc: `{}` is not a whole number",
            given.map_or("", |g| &g.1)
        ),
        Some(Ok(nc)) => nc,
        None => 0,
    };
    if EstimatorKind::from_name(&args.method).is_some_and(|k| k.keys().contains(&"nc")) && nc == 0 {
        bail!(
            "--method {} estimates an ARMAX model and needs --nc N (1 ≤ N ≤ {})",
            args.method,
            ArxOrders::MAX_NC
        );
    }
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
        if args.method == "batch" && nc > 0 {
            bail!("--method batch fits ARX models only");
        }
        ArxOrders::from_lists(args.na, &nb, &nk, nc)
    };
    Ok(orders
        .map_err(|e| anyhow!("{e}"))?
        .with_constant(args.constant))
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
            offline::arx_name(orders),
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
    let name = offline::model_name(orders);
    say!(
        "{name} by {} on {rows} samples → {}",
        args.method,
        out.display()
    );
    for line in offline::polynomials(orders, theta, names, &args.u) {
        say!("{line}");
    }
}

/// The excitation and identifiability lines, and their warnings.
fn say_excitation(args: &IdentifyArgs, exc: &Excitation, model_name: &str) {
    for line in exc.report() {
        say!("{line}");
    }
    if let Some(w) = exc.warning(model_name) {
        eprintln!("warning: {}: {w}", args.data.display());
    }
}

/// The poles, zeros, noise roots and the residual analysis.
fn say_structure(model: &ArxParameters<'_, f64>, validation: Option<&Validation>) {
    match analysis::poles(model) {
        Ok(p) => say!("  poles: {}", analysis::format_roots(&p)),
        Err(e) => say!("  poles: not computed ({e})"),
    }
    match analysis::zeros(model) {
        Ok(z) => say!("  zeros: {}", analysis::format_roots(&z)),
        Err(e) => say!("  zeros: not computed ({e})"),
    }
    if model.orders().nc() > 0 {
        say!("  {}", noise_roots(model.c()));
    }
    match validation {
        Some(v) => {
            for line in v.report() {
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
        Some(r) => format!("C roots: {} ({verdict})", analysis::format_roots(&r)),
        None => format!("C roots: not computed ({verdict})"),
    }
}
