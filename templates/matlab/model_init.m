{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function m = {{ name }}_model_init(p)
%{{ name | upper }}_MODEL_INIT  The matrices at p, for simulation.
%   m = {{ name }}_model_init(p) has fields A, B, E, Cy, Dyu, Dyw.
[A, B, E] = {{ name }}_state_space(p);
[~, ~, ~, Cy, Dyu, Dyw] = {{ name }}_output_matrices(p);
m = struct();
m.A = A;
m.B = B;
m.E = E;
m.Cy = Cy;
m.Dyu = Dyu;
m.Dyw = Dyw;
end
