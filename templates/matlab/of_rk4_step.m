{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{{ m::dynamic_rk4_step(name=name, prefix="of", controller="output feedback") }}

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
