{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{%- if robust and robust.order > 0 %}

function [x, xc] = {{ name }}_rsf_rk4_step(m, x, xc, d, h)
%{{ name | upper }}_RSF_RK4_STEP  One RK4 step of the plant with the continuous robust controller.
%   [x, xc] = {{ name }}_rsf_rk4_step(m, x, xc, d, h), m from {{ name }}_model_init, d held.
x = x(:);
xc = xc(:);
d = d(:);
[k1, c1] = closed_loop(m, x, xc, d);
[k2, c2] = closed_loop(m, x + 0.5 * h * k1, xc + 0.5 * h * c1, d);
[k3, c3] = closed_loop(m, x + 0.5 * h * k2, xc + 0.5 * h * c2, d);
[k4, c4] = closed_loop(m, x + h * k3, xc + h * c3, d);
x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
xc = xc + h / 6 * (c1 + 2 * c2 + 2 * c3 + c4);
end

function [dx, dxc] = closed_loop(m, x, xc, d)
[dxc, u] = {{ name }}_rsf_continuous(xc, x);
dx = m.A * x + m.B * u + m.E * d;
end
{%- else %}

function x = {{ name }}_rsf_rk4_step(m, x, d, h)
%{{ name | upper }}_RSF_RK4_STEP  One RK4 step of x_dot = A x + B K x + E d (robust K), d held over the step.
%   x = {{ name }}_rsf_rk4_step(m, x, d, h) with m from {{ name }}_model_init.
x = x(:);
d = d(:);
f = @(x) m.A * x + m.B * {{ name }}_rsf_control(x) + m.E * d;
k1 = f(x);
k2 = f(x + 0.5 * h * k1);
k3 = f(x + 0.5 * h * k2);
k4 = f(x + h * k3);
x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
end
{%- endif %}
