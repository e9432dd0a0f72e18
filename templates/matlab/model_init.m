{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function m = {{ name }}_model_init(p)
%{{ name | upper }}_MODEL_INIT  The matrices at p, for simulation.
%   m = {{ name }}_model_init(p) has fields A, B, E, Cy, Dyu, Dyw.
{%- if equilibrium_solve %}
% One equilibrium solve for every matrix.
{{- m::unsettled(name=name, solve=equilibrium_solve) }}
end
[A, B, E] = {{ name }}_state_space(p, z);
[~, ~, ~, Cy, Dyu, Dyw] = {{ name }}_output_matrices(p, z);
{%- else %}
[A, B, E] = {{ name }}_state_space(p);
[~, ~, ~, Cy, Dyu, Dyw] = {{ name }}_output_matrices(p);
{%- endif %}
m = struct();
m.A = A;
m.B = B;
m.E = E;
m.Cy = Cy;
m.Dyu = Dyu;
m.Dyw = Dyw;
end
