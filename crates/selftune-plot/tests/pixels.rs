//! Nothing of a curve is drawn outside the plotting area (issue 18 §6): noisy
//! traces used to cross the frame into the title and the axis labels.
//!
//! Each chart is rendered to an in-memory RGB bitmap; every pixel in a curve's exact
//! colour must lie inside the plotting area (or the zoom's) or in the legend strip.

use selftune_plot::{render_line_chart, ChartLayout, LineChart, Marker, Series};

const RED: (u8, u8, u8) = (214, 39, 40);
const BLUE: (u8, u8, u8) = (31, 119, 180);

/// A deterministic noisy signal: a linear congruential generator, values in [−1, 1].
fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
        .collect()
}

/// The pixels of colour `c` outside the plotting areas and the legend strip.
fn strays(buf: &[u8], size: (u32, u32), layout: &ChartLayout, c: (u8, u8, u8)) -> Vec<(i32, i32)> {
    let mut out = Vec::new();
    let mut inside = 0usize;
    for y in 0..size.1 as i32 {
        for x in 0..size.0 as i32 {
            let i = 3 * (y as usize * size.0 as usize + x as usize);
            if (buf[i], buf[i + 1], buf[i + 2]) != c {
                continue;
            }
            let in_plot =
                layout.plot.contains(x, y) || layout.zoom.is_some_and(|z| z.contains(x, y));
            if in_plot {
                inside += 1;
            } else if !layout.header.contains(x, y) {
                out.push((x, y));
            }
        }
    }
    assert!(inside > 100, "the curve was not drawn ({inside} pixels)");
    out
}

fn check(chart: &LineChart<'_>, colours: &[(u8, u8, u8)]) {
    let size = chart.size();
    let mut buf = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    let layout = render_line_chart(chart, &mut buf, size).unwrap();
    for &c in colours {
        let s = strays(&buf, size, &layout, c);
        assert!(
            s.is_empty(),
            "{} pixels of {c:?} outside the plot area, first {:?}",
            s.len(),
            &s[..s.len().min(5)]
        );
    }
}

#[test]
fn noisy_curves_stay_inside_the_plotting_area() {
    let n = 3000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.005).collect();
    let a = noise(n, 1);
    let b: Vec<f64> = noise(n, 2).iter().map(|v| 0.5 * v + 0.2).collect();
    let mut chart = LineChart::new("noise", "time (s)", "value");
    chart.series = vec![
        Series::new("a", &t, &a).color(BLUE),
        Series::new("b", &t, &b).color(RED),
    ];
    check(&chart, &[BLUE, RED]);
}

#[test]
fn a_zoom_window_and_a_robust_range_clip_at_the_frame() {
    let n = 3000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.005).collect();
    let mut y: Vec<f64> = noise(n, 3).iter().map(|v| 1.0 + 0.001 * v).collect();
    // One far spike that the robust range leaves out: it is clipped at the frame.
    y[1700] = 1.5;
    y[1701] = -0.5;
    let mut chart = LineChart::new("zoom", "time (s)", "value");
    chart.series = vec![Series::new("y", &t, &y).color(RED)];
    chart.markers = vec![Marker {
        x: 8.5,
        label: "event".into(),
    }];
    chart.zoom = Some((8.0, 10.0));
    chart.robust_y = true;
    check(&chart, &[RED]);
}

#[test]
fn curves_near_f64_max_stay_inside_too() {
    let t: Vec<f64> = (0..200).map(f64::from).collect();
    let y: Vec<f64> = noise(200, 4).iter().map(|v| v * 1.7e308).collect();
    let mut chart = LineChart::new("huge", "time (s)", "value");
    chart.series = vec![Series::new("y", &t, &y).color(BLUE)];
    check(&chart, &[BLUE]);
}
