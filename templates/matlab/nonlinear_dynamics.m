{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function xdot = {{ name }}_nonlinear_dynamics(p, x, u, d)
%{{ name | upper }}_NONLINEAR_DYNAMICS  The nonlinear equations of motion, x_dot = f(x, u, d).
%   xdot = {{ name }}_nonlinear_dynamics(p, x, u, d); here x = [q; q_dot] in absolute
%   coordinates (q = equilibrium + deviation).
xdot = zeros({{ nx }}, 1);
{%- if nonlinear %}
{{- m::body(r=nonlinear) }}
{%- endif %}
end
