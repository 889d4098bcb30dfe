//! Readable labels and tick numbers: `DDPG · prioritized` for the
//! configuration `algorithm=ddpg replay=prioritized` (the axis names go in the
//! legend's title), `20` not `20.0`, `-1800` not `-1800.0`.

/// A grid value as shown: algorithms by their paper names, others as written.
fn value(axis: &str, v: &str) -> String {
    match (axis, v) {
        ("algorithm", "ddpg") => "DDPG".into(),
        ("algorithm", "td3") => "TD3".into(),
        ("algorithm", "sac") => "SAC".into(),
        ("algorithm", "sac_autotune") => "SAC-autotune".into(),
        ("algorithm", "d4pg") => "D4PG".into(),
        _ => v.to_owned(),
    }
}

/// The (axis, value) pairs of a configuration label `a=x b=y`.
fn grid_values(config: &str) -> Vec<(String, String)> {
    config
        .split(' ')
        .filter_map(|part| part.split_once('='))
        .map(|(axis, v)| (axis.to_owned(), value(axis, v)))
        .collect()
}

/// Each grid value of a configuration as shown: names as they are (`DDPG`,
/// `prioritized`), a number or list with its axis (`batch_size=256`).
pub fn shown_values(config: &str) -> Vec<(String, String)> {
    grid_values(config)
        .into_iter()
        .map(|(axis, v)| {
            let bare = v.parse::<f64>().is_err() && !v.starts_with('[') && v != "true" && v != "false";
            let shown = if bare { v } else { format!("{axis}={v}") };
            (axis, shown)
        })
        .collect()
}

/// `algorithm=ddpg replay=prioritized` → `DDPG · prioritized`,
/// `algorithm=sac batch_size=256` → `SAC · batch_size=256`; a label without grid
/// values (a one-configuration sweep) stays as it is.
pub fn config_label(config: &str) -> String {
    let values = shown_values(config);
    if values.is_empty() {
        return config.to_owned();
    }
    values.into_iter().map(|(_, v)| v).collect::<Vec<_>>().join(" · ")
}

/// The legend's title: the axis names, `algorithm · replay`.
pub fn legend_title(axes: &[String]) -> String {
    axes.join(" · ")
}

/// A tick value: whole numbers without a decimal point, others with at most
/// three decimals and no trailing zeros.
pub fn tick(x: f64) -> String {
    if !x.is_finite() {
        return String::new();
    }
    if (x - x.round()).abs() < 1e-9 * x.abs().max(1.0) {
        return format!("{}", x.round() as i64);
    }
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_read_as_grid_values() {
        assert_eq!(config_label("algorithm=ddpg replay=prioritized"), "DDPG · prioritized");
        assert_eq!(config_label("algorithm=sac_autotune"), "SAC-autotune");
        assert_eq!(config_label("algorithm=d4pg replay=uniform"), "D4PG · uniform");
        assert_eq!(config_label("gate"), "gate");
        assert_eq!(
            config_label("algorithm=sac batch_size=256 hidden=[64,64]"),
            "SAC · batch_size=256 · hidden=[64,64]"
        );
        assert_eq!(legend_title(&["algorithm".into(), "replay".into()]), "algorithm · replay");
    }

    #[test]
    fn ticks_have_no_trailing_zeros() {
        assert_eq!(tick(20.0), "20");
        assert_eq!(tick(-1800.0), "-1800");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(0.1 + 0.2), "0.3");
        assert_eq!(tick(-0.0), "0");
    }
}
