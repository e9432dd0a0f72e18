{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function x = {{ name }}_sf_rk4_step(m, x, d, h)
%{{ name | upper }}_SF_RK4_STEP  One RK4 step of x_dot = A x + B K x + E d, d held over the step.
%   x = {{ name }}_sf_rk4_step(m, x, d, h) with m from {{ name }}_model_init.
x = x(:);
d = d(:);
f = @(x) m.A * x + m.B * {{ name }}_sf_control(x) + m.E * d;
k1 = f(x);
k2 = f(x + 0.5 * h * k1);
k3 = f(x + 0.5 * h * k2);
k4 = f(x + h * k3);
x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
end
