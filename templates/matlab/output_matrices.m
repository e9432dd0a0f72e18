{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [Cz, Dzu, Dzw, Cy, Dyu, Dyw] = {{ name }}_output_matrices(p)
%{{ name | upper }}_OUTPUT_MATRICES  z = Cz x + Dzu u + Dzw d and y = Cy x + Dyu u + Dyw d.
%   Performance outputs z: {% for s in performance %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
%   Measured outputs y: {% for s in measured %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
Cz = zeros({{ nz }}, {{ nx }});
Dzu = zeros({{ nz }}, {{ nu }});
Dzw = zeros({{ nz }}, {{ nd }});
Cy = zeros({{ ny }}, {{ nx }});
Dyu = zeros({{ ny }}, {{ nu }});
Dyw = zeros({{ ny }}, {{ nd }});
{%- if equilibrium_check %}
ok = {{ name }}_check_equilibrium(p);
if ~ok
  Cz = NaN({{ nz }}, {{ nx }});
  Dzu = NaN({{ nz }}, {{ nu }});
  Dzw = NaN({{ nz }}, {{ nd }});
  Cy = NaN({{ ny }}, {{ nx }});
  Dyu = NaN({{ ny }}, {{ nu }});
  Dyw = NaN({{ ny }}, {{ nd }});
  return;
end
{%- endif %}
{%- if equilibrium_solve %}
[z, ok, why] = {{ name }}_equilibrium(p);
if ~ok
  error('{{ name }}:equilibrium', 'no operating point at these parameters: %s', why);
end
{%- endif %}
{{- m::body(r=outputs) }}
end
