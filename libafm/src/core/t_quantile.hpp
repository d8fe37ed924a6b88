// Internal: the Student-t quantile, the one copy every 95 % interval of the library uses
// (adhesion's group means, friction's regressions and budgets, contact's asperity radii).
#pragma once

namespace afm {

/// Two-sided Student-t quantile t_{1 - (1-p)/2, dof} (GSL gsl_cdf_tdist_Pinv); dof may be
/// fractional (Welch-Satterthwaite, JCGM 100 G.4); dof above 1e7 or infinite gives the
/// normal quantile. Throws InvalidArgument unless dof > 0.
double t_quantile(double p, double dof);

}  // namespace afm
