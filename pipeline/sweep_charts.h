// SPDX-License-Identifier: MIT
// Charts of a sweep's results, drawn from its summary (DIR/summary.csv, written by run_sweep()):
// shape and fate maps over the impact parameters (alpha, Fr, phi, nu, spin axis), the crater's
// aspect and size (against the Uehara et al. law, paper eq. 4), the projectile's displacements
// under spin (the granular Magnus effect), the shape x fate matrix and the penetration scaling
// delta_y phi^n ~ D_p^(2/3) H^(1/3) with n fitted, and a convergence series in bed size (the crater
// against the bed's, or its live region's, diameter). Only `done` rows are plotted; columns are read
// by header name, so summaries with other varied keys or more metrics read the same.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "render/chart.h"

namespace cratersim::pipeline {

/// The least tolerance of a crater metric, as a share of its reference value: a difference within
/// max(seed spread, this share) is free (the speed-accuracy study's tolerance, pipeline/study.h;
/// the bands of the bed-size chart).
inline constexpr double kRelativeTolerance = 0.03;

/// A CSV file read by column name: RFC 4180 fields ("..." with "" escapes, commas and newlines
/// inside quotes); an empty field is no value.
struct SummaryTable {
    struct Row {
        int line = 0;  ///< 1-based line of the file where the row starts
        std::vector<std::string> fields;  ///< as many as the header (short rows padded with "")
    };
    std::string path;
    std::vector<std::string> header;
    std::vector<Row> rows;

    /// The index of `name` in the header, if there.
    std::optional<std::size_t> find(const std::string& name) const;
    /// The index of `name`. \throws InputError naming the file and the column; `why` says who needs it.
    std::size_t column(const std::string& name, const std::string& why) const;
    /// The row's field (empty where the row is short).
    const std::string& text(const Row& row, std::size_t column) const;
    /// The row's field as a number; NaN when empty (or "nan").
    /// \throws InputError naming the file, line and column for text that is no number.
    double number(const Row& row, std::size_t column) const;
};

/// Reads a summary CSV. \throws IoError when it cannot be read; InputError for an empty file, a
/// header with an empty or repeated name, an unterminated quote or a row longer than the header.
SummaryTable read_summary_csv(const std::string& path);

/// The fates and crater classes in the summary's spelling, in the paper's order.
const std::vector<std::string>& fate_names();
const std::vector<std::string>& crater_class_names();
/// The spin axes (scene key impact.spin.axis).
const std::vector<std::string>& spin_axis_names();

/// The shape x fate matrix of the done cases that have both (the paper's correlation figure).
struct ShapeFateMatrix {
    std::vector<std::string> classes;  ///< crater_class_names()
    std::vector<std::string> fates;  ///< fate_names()
    std::vector<std::vector<std::size_t>> counts;  ///< [class][fate]
    std::size_t total = 0;  ///< cases counted
    /// counts[c][f] in per cent of `total` (0 when there is none).
    double percent(std::size_t c, std::size_t f) const;
};

/// \throws InputError for a missing status, fate or crater_class column, or a fate or class
///         outside the allowed names (naming the file, line and column).
ShapeFateMatrix count_shape_fate(const SummaryTable& summary);

/// The exponent n of delta_y phi^n = c X (X = D_p^(2/3) H^(1/3)): least squares of
/// ln(delta_y / X) on ln(phi) over the points with delta_y > 0, X > 0, phi > 0 (slope -n,
/// intercept ln c). With fewer than two distinct phi nothing is fitted: n = 9/2, the group's
/// earlier value, and c is the geometric mean of delta_y phi^n / X.
struct PenetrationFit {
    double n = 4.5;
    double log_c = 0.0;  ///< ln c (c in m^0: delta_y and X are both lengths)
    bool fitted = false;
    std::size_t points = 0, distinct_phi = 0;
};
PenetrationFit fit_penetration_exponent(const std::vector<double>& delta_y_m, const std::vector<double>& x_m,
                                        const std::vector<double>& phi);

/// The charts `cratersim plot --chart` draws, in order (alpha-fr, phi-fr, ...).
const std::vector<std::string>& sweep_chart_names();

/// One chart of a summary, ready to write (render::write_figure).
struct SweepChart {
    std::string name;
    render::Figure figure;
    std::size_t cases = 0;  ///< done cases drawn
    std::size_t done = 0, rows = 0;  ///< done rows, all rows of the summary
    /// What the reader should know: cases left out and why, too few cases for a line or a fit.
    std::vector<std::string> notes;
    /// False when nothing can be drawn; `needs` then says what the chart needs.
    bool drawable = true;
    std::string needs;
    std::vector<std::pair<std::string, double>> values;  ///< e.g. {"n", 3.02} of the penetration fit
};

/// Builds chart `name` from a summary (the figure has no metadata: the caller adds the command).
/// \throws InputError for an unknown name (listing the allowed ones), a missing column (naming
///         the file and the column) or a value that is no number or no allowed name.
SweepChart build_sweep_chart(const SummaryTable& summary, const std::string& name);

}  // namespace cratersim::pipeline
