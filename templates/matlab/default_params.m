{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function p = {{ name }}_default_params()
%{{ name | upper }}_DEFAULT_PARAMS  The parameters of {{ name }} with the spec's values.
%   p = {{ name }}_default_params() returns a struct with one field per parameter; change
%   fields and pass it to {{ name }}_state_space, {{ name }}_dynamics, ... (no
%   regeneration needed).
%
{%- for line in description %}
%   {{ line }}{% if loop.last %}.{% endif %}
{%- endfor %}
p = struct();
{%- for p in parameters %}
p.{{ p.name }} = {{ p.value }};{% if p.description or p.unit %} % {{ p.description }}{% if p.unit %} [{{ p.unit }}]{% endif %}{% endif %}
{%- endfor %}
end
