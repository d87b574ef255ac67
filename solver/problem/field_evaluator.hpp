#pragma once
// One material or boundary field (a constant, an expression or an image) evaluated at
// points, bin centres and, for directional sources, ordinate directions; one parser per
// field, so an evaluator belongs to one thread.

#include <muParser.h>

#include <glm/vec3.hpp>

#include "quadrature/product_quadrature.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate {

class FieldEvaluator {
 public:
  explicit FieldEvaluator(const FieldSpec& spec, double time = 0.0) : spec_(spec) {
    if (!spec.is_expression()) return;
    const char* names[9] = {"x", "y", "z", "nu", "mu", "phi", "ox", "oy", "oz"};
    for (int i = 0; i < (spec.directional ? 9 : 4); ++i) parser_.DefineVar(names[i], &vars_[i]);
    time_ = time;
    if (spec.time_dependent) parser_.DefineVar("t", &time_);
    parser_.SetExpr(spec.expression);
  }
  double operator()(const glm::dvec3& p, double nu, const quadrature::Ordinate* o = nullptr) {
    if (spec_.sampled) return spec_.sampled->at(p);
    if (!spec_.is_expression()) return spec_.constant;
    vars_[0] = p.x, vars_[1] = p.y, vars_[2] = p.z, vars_[3] = nu;
    if (o)
      vars_[4] = o->mu, vars_[5] = o->phi, vars_[6] = o->omega.x, vars_[7] = o->omega.y,
      vars_[8] = o->omega.z;
    try {
      return parser_.Eval();
    } catch (const mu::Parser::exception_type& e) {
      throw MaterialError(spec_.origin + ": " + e.GetMsg());
    }
  }

 private:
  const FieldSpec& spec_;
  mu::Parser parser_;
  double vars_[9] = {};
  double time_ = 0.0;
};

}  // namespace ordinate
