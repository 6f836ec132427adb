#include "helix_rod/ros/solve_service.h"

#include <ros/console.h>

#include "helix_rod/equilibria/steepest_descent.h"
#include "helix_rod/follow/answers.h"
#include "helix_rod/ros/conversions.h"
#include "helix_rod/util.h"

namespace helix_rod {

SolveService::SolveService(ros::NodeHandle& nh, const std::string& name, const ParameterStore& params,
                           FrameResolver& frames)
    : name_(name), params_(params), frames_(frames) {
  server_ = nh.advertiseService("solve", &SolveService::call, this);
}

bool SolveService::fail(const std::string& why, const std_msgs::Header& header, SolveRod::Response& res) const {
  res.success = false;
  res.message = why;
  res.configuration = errorConfiguration(core::Status::INVALID_INPUT, why, header);
  ROS_WARN_THROTTLE(1.0, "%s: ~solve rejected: %s", name_.c_str(), why.c_str());
  return true;  // the service call itself succeeds; success=false carries the error
}

RodConfiguration SolveService::configuration(core::RodReport r, const Context& c) const {
  core::applyGravity(c.gravity, &r);
  return toConfigurationMsg(std::move(r), c.header);
}

bool SolveService::call(SolveRod::Request& req, SolveRod::Response& res) {
  Context c;
  c.t0 = Clock::now();
  c.params = params_.get();
  c.header.stamp = ros::Time::now();
  c.header.frame_id = c.params.base_frame;
  core::RodParameters& rp = c.rod_parameters;
  rp = c.params.rod;  // a zero field takes the node's parameter
  if (req.rod.youngs_modulus != 0.0) rp.youngs_modulus = req.rod.youngs_modulus;
  if (req.rod.poisson_ratio != 0.0) rp.poisson_ratio = req.rod.poisson_ratio;
  if (req.rod.diameter != 0.0) rp.diameter = req.rod.diameter;
  if (req.rod.length != 0.0) rp.length = req.rod.length;
  const std::string rod_error = core::validate(rp);
  if (!rod_error.empty()) return fail("rod: " + rod_error, c.header, res);
  if (req.samples == 1 || req.samples > 100000)
    return fail("invalid samples = " + std::to_string(req.samples) +
                    ": valid range is 0 (node default) or [2, 100000]",
                c.header, res);
  c.rod = core::Rod::fromParameters(rp);
  c.gravity = core::gravityEstimate(rp, c.params.density);
  c.rules.compute_stability = c.params.compute_stability;
  c.rules.prefer_stable = c.params.prefer_stable;
  c.rules.sampling = core::sceneOptions(c.params, rp.diameter);
  if (req.search_budget != 0.0 &&
      !(req.search_budget >= core::kMinSearchBudget && req.search_budget <= core::kMaxSearchBudget))
    return fail("invalid search_budget = " + core::num(req.search_budget) +
                    ": valid range is 0 (the node's ~search_budget) or [0.25, 16]",
                c.header, res);
  c.rules.search = core::scaledSearch(req.search_budget != 0.0 ? req.search_budget : c.params.search_budget);
  const std::string method = req.method.empty() ? "direct" : req.method;
  if (method != "direct" && method != "steepest_descent")
    return fail("unknown method '" + req.method + "': valid methods are \"\" or \"direct\" (closed form) and "
                "\"steepest_descent\" (the paper's)", c.header, res);
  using Req = SolveRod::Request;
  if (req.mode == Req::CONSTANTS) {
    if (method != "direct")
      return fail("method '" + method + "' does not apply to CONSTANTS requests: use \"direct\"", c.header, res);
    return constants(req, c, res) || fail(res.message, c.header, res);
  }
  if (req.mode == Req::CLAMPED_WRENCH || req.mode == Req::CLAMPED_POSE || req.mode == Req::BASE_WRENCH) {
    if (method != "direct")
      return fail("method '" + method + "' does not apply to the clamped modes (3-5): use \"direct\"", c.header, res);
    return clamped(req, c, res) || fail(res.message, c.header, res);
  }
  if (req.mode == Req::WRENCH || req.mode == Req::AXIAL) return helix(req, method, c, res);
  return fail("unknown mode " + std::to_string(req.mode) +
                  ": valid modes are 0 (WRENCH), 1 (AXIAL), 2 (CONSTANTS), 3 (CLAMPED_WRENCH), 4 (CLAMPED_POSE), "
                  "5 (BASE_WRENCH)",
              c.header, res);
}

bool SolveService::helix(const SolveRod::Request& req, const std::string& method, const Context& c,
                         SolveRod::Response& res) {
  const bool descent = method == "steepest_descent";
  core::Solution sol;
  core::SteepestDescentResult sd;
  int iterations = 0;
  if (req.mode == SolveRod::Request::WRENCH) {
    core::Load load;
    std::string err;
    if (!frames_.toLoad(req.wrench, &load, &err)) return fail(err, c.header, res);
    if (descent)
      sd = core::steepestDescentWrench(c.rod, load.force, load.torque);
    else
      sol = core::solveWrench(c.rod, load.force, load.torque);
  } else if (descent) {
    sd = core::steepestDescentAxial(c.rod, req.axial_force, req.axial_moment, req.twist_moment);
  } else {
    sol = core::solveAxial(c.rod, req.axial_force, req.axial_moment, req.twist_moment);
  }
  if (descent) {
    if (!sd.converged)
      return fail("steepest_descent did not converge (" + std::to_string(sd.iterations) + " iterations): " +
                      sd.message,
                  c.header, res);
    sol = sd.solution();
    iterations = sd.iterations;
  }
  if (!sol.ok()) return fail(std::string(core::toString(sol.status)) + ": " + sol.message, c.header, res);
  const core::HelixAnswer answer =
      core::answerHelix(c.rod, sol, c.rod_parameters.diameter, method, iterations, c.rules);
  for (const core::RodReport& r : answer.branches) res.branches.push_back(configuration(r, c));
  const core::HelixShape shape(sol.branches[answer.selected]);
  std::vector<core::CenterlineSample> samples;
  shape.sample(req.samples != 0 ? req.samples : core::pathSamples(shape, c.rules.sampling), &samples);
  toPathMsg(samples, c.header, &res.centerline);
  res.configuration = res.branches[answer.selected];
  res.configuration.pipeline_time = core::secondsSince(c.t0);
  res.success = true;
  res.message = sol.message.empty() ? "ok" : sol.message;
  return true;
}

bool SolveService::constants(const SolveRod::Request& req, const Context& c, SolveRod::Response& res) {
  const core::ConstantsAnswer a = core::answerConstants(
      c.rod, c.rod_parameters.diameter, core::EllipticConstants{req.a, req.l, req.m, req.p}, req.samples, c.rules);
  res.message = a.message;
  if (!a.ok) return false;
  res.configuration = configuration(a.report, c);
  res.configuration.pipeline_time = core::secondsSince(c.t0);
  res.branches.assign(1, res.configuration);
  const core::EllipticConfiguration& cf = a.configuration;
  std::vector<core::CenterlineSample> samples(cf.s.size());
  for (std::size_t i = 0; i < samples.size(); ++i)
    samples[i] = core::CenterlineSample{cf.s[i], cf.position[i], cf.orientation[i]};
  toPathMsg(samples, c.header, &res.centerline);
  res.success = true;
  return true;
}

bool SolveService::clamped(const SolveRod::Request& req, const Context& c, SolveRod::Response& res) {
  using Req = SolveRod::Request;
  core::ClampedSolution sol;
  core::ClampedTarget target;
  core::Boundary boundary = core::Boundary::CLAMPED;
  std::string err;
  auto invalid = [&res](const std::string& why) {
    res.message = why;
    return false;
  };
  if (req.mode == Req::CLAMPED_WRENCH) {
    core::Load load;
    if (!frames_.toLoad(req.wrench, &load, &err)) return invalid(err);
    target = core::ClampedTarget{false, load.force, load.torque, core::Pose{}};
    core::ClampedOptions co;
    co.search = c.rules.search;
    sol = core::solveClampedWrench(c.rod, load.force, load.torque, co);
  } else if (req.mode == Req::CLAMPED_POSE) {
    if (!FrameResolver::checkedPose(req.tip_pose, &target.tip, &err)) return invalid(err);
    target.held_tip = true;
    boundary = core::Boundary::BOTH_CLAMPED;
    core::ClampedOptions co;
    co.search = c.rules.search;
    sol = core::solveClampedPose(c.rod, target.tip, co);
  } else {  // BASE_WRENCH: the chart, only labelled
    if (req.boundary != Req::BOUNDARY_CLAMPED && req.boundary != Req::BOUNDARY_BOTH_CLAMPED)
      return invalid("invalid boundary = " + std::to_string(req.boundary) +
                     " for BASE_WRENCH: 1 (BOUNDARY_CLAMPED: the tip load is dead) or 2 (BOUNDARY_BOTH_CLAMPED: the "
                     "tip is held)");
    boundary = static_cast<core::Boundary>(req.boundary);
    sol = core::chartSolution(c.rod, fromMsg(req.base_wrench.force), fromMsg(req.base_wrench.torque));
  }
  if (sol.status == core::Status::INVALID_INPUT) return invalid(sol.message);
  const core::ClampedTarget* settle = req.mode == Req::BASE_WRENCH ? nullptr : &target;
  core::ClampedAnswer a =
      core::answerClamped(c.rod, c.rod_parameters.diameter, std::move(sol), boundary, settle, c.rules);
  for (const core::RodReport& r : a.branches) res.branches.push_back(configuration(r, c));
  res.message = a.message;
  if (!a.ok) {
    res.success = false;
    res.configuration = errorConfiguration(core::Status::NO_EQUILIBRIUM, res.message, c.header);
    res.configuration.boundary = static_cast<uint8_t>(boundary);
    res.configuration.pipeline_time = core::secondsSince(c.t0);
    ROS_WARN_THROTTLE(1.0, "%s: ~solve: %s", name_.c_str(), res.message.c_str());
    return true;
  }
  if (req.samples != 0 && req.samples != a.samples.size()) core::sampleClamped(a.selected.rod, req.samples, &a.samples);
  toPathMsg(a.samples, c.header, &res.centerline);
  res.configuration = res.branches.front();
  res.configuration.pipeline_time = core::secondsSince(c.t0);
  res.success = true;
  return true;
}

}  // namespace helix_rod
