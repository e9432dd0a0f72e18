{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function u = {{ name }}_rsf_control(x)
%{{ name | upper }}_RSF_CONTROL  The robust state feedback u = K x ([synthesis.robust]: one gain for
%   every vertex of its parameter box and fault modes).
u = zeros({{ nu }}, 1);
{%- if robust %}
{{- m::body(r=robust.continuous) }}
{%- endif %}
end
