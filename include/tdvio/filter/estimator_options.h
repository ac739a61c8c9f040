// Options of the tdvio EKF (Li & Mourikis, IJRR 2014, sec. 4): one struct, the modules'
// option structs nested in it, each section of the YAML file one of them:
//
//   mode, estimate_td, estimate_extrinsics, max_pending_frames   (this struct)
//   prior:        PriorOptions         (tdvio/filter/init_options.h)
//   init:         InitOptions          (tdvio/filter/init_options.h)
//   propagation:  PropagatorOptions    (tdvio/propagation/propagator_options.h)
//   update:       MapUpdaterOptions    (tdvio/update/update_options.h), with update.pnp
//   msckf:        MsckfModeOptions     (tdvio/filter/msckf_options.h), with msckf.triangulation
//   slam:         SlamOptions          (tdvio/filter/slam_options.h)
//   health:       HealthOptions        (tdvio/filter/health.h)
//
// Defaults are in code; every key is listed once, in the structs' Fields() tables
// (tdvio/core/options_table.h), which drive loading (strict: an unknown key, a bad type or
// value is an InputError naming the file and the key), validate(), the printed effective
// configuration and config/estimator.yaml, the complete file of defaults
// (`tdvio_config > config/estimator.yaml`; a test keeps it current).
#pragma once

#include <ostream>
#include <string>

#include "tdvio/core/options_table.h"
#include "tdvio/filter/health.h"
#include "tdvio/filter/identifiability.h"
#include "tdvio/filter/init_options.h"
#include "tdvio/filter/msckf_options.h"
#include "tdvio/filter/slam_options.h"
#include "tdvio/propagation/propagator_options.h"
#include "tdvio/update/update_options.h"

namespace tdvio {

enum class FilterMode { kMap, kMsckf, kSlam };
inline constexpr OptionChoice<FilterMode> kFilterModeChoices[] = {
    {FilterMode::kMap, "map"}, {FilterMode::kMsckf, "msckf"}, {FilterMode::kSlam, "slam"}};
inline std::string FilterModeName(FilterMode m) { return ChoiceName(kFilterModeChoices, m); }
inline bool ParseFilterMode(const std::string& s, FilterMode* m) {
  return ParseChoice(kFilterModeChoices, s, m);
}

struct EstimatorOptions {
  FilterMode mode = FilterMode::kMap;  ///< kMap, kMsckf or kSlam

  // What is estimated (a variable not estimated is held at its initial value).
  bool estimate_td = true;
  bool estimate_extrinsics = true;

  /// Frames waiting for IMU coverage (t_cam + td_hat beyond the newest IMU sample); the
  /// oldest is dropped (and counted) beyond this.
  int max_pending_frames = 50;

  PriorOptions prior;
  InitOptions init;
  PropagatorOptions propagation;
  MapUpdaterOptions update;
  MsckfModeOptions msckf;
  SlamOptions slam;
  HealthOptions health;
  IdentifiabilityOptions identifiability;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Choice("mode", s.mode, kFilterModeChoices,
             "map: known landmarks (a board); msckf: visual-inertial odometry; slam: "
             "landmarks in the state (slam.hybrid: with MSCKF tracks)");
    t.Field("estimate_td", s.estimate_td, OptionRange::Any(), "estimate the time offset td");
    t.Field("estimate_extrinsics", s.estimate_extrinsics, OptionRange::Any(),
            "estimate the camera-IMU extrinsics");
    t.Field("max_pending_frames", s.max_pending_frames, OptionRange::AtLeast(1),
            "frames waiting for IMU data at most (the oldest is dropped)");
    t.Section("prior", s.prior);
    t.Section("init", s.init);
    t.Section("propagation", s.propagation);
    t.Section("update", s.update);
    t.Section("msckf", s.msckf);
    t.Section("slam", s.slam);
    t.Section("health", s.health);
    t.Section("identifiability", s.identifiability);
  }

  /// "" when valid, else the reason (names the offending key, e.g. "msckf.max_clones").
  std::string validate() const;
  /// The effective configuration, as YAML that LoadEstimatorOptions reads back.
  void Print(std::ostream& os) const;
};

/// Writes `options` as a complete YAML file, every key with its comment (allowed values,
/// units): config/estimator.yaml is this for the defaults.
void WriteEstimatorOptionsYaml(std::ostream& os, const EstimatorOptions& options);

/// Reads options from a YAML file; keys not given keep their values in `base`. Throws
/// InputError naming the file and key for an unknown (or moved) key, a bad type or a bad
/// enum value, and (after loading) if validate() fails.
/// `base`: the options the keys given override (a protocol's defaults, say).
EstimatorOptions LoadEstimatorOptions(const std::string& path,
                                      const EstimatorOptions& base = EstimatorOptions());
/// Same, from YAML text; `source` names it in error messages.
EstimatorOptions ParseEstimatorOptions(const std::string& yaml_text,
                                       const std::string& source = "<string>",
                                       const EstimatorOptions& base = EstimatorOptions());

}  // namespace tdvio
