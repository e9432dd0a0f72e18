{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [x, xc] = {{ name }}_of_rk4_step(m, x, xc, d, h)
%{{ name | upper }}_OF_RK4_STEP  One RK4 step of the plant with the continuous output feedback.
%   [x, xc] = {{ name }}_of_rk4_step(m, x, xc, d, h), m from {{ name }}_model_init, d held.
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
{%- if output_feedback and output_feedback.controls_first %}
% y depends on u and the controller has no feedthrough: u = Cc xc first.
[~, u] = {{ name }}_of_continuous(xc, zeros({{ ny }}, 1));
y = m.Cy * x + m.Dyu * u + m.Dyw * d;
{%- else %}
% y does not depend on u.
y = m.Cy * x + m.Dyw * d;
{%- endif %}
[dxc, u] = {{ name }}_of_continuous(xc, y);
dx = m.A * x + m.B * u + m.E * d;
end
