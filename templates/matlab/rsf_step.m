{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [s, u] = {{ name }}_rsf_step(s, x)
%{{ name | upper }}_RSF_STEP  One sample of the robust state feedback, discretized by Tustin.
%   [s, u] = {{ name }}_rsf_step(s, x): u = Cd w + Dd x, then w <- Ad w + Bd x, with w = s.xc
%   and the sample time {% if robust %}{{ robust.sample_time }}{% endif %} s.
xc = s.xc;
x = x(:);
u = zeros({{ nu }}, 1);
xc_next = zeros({% if robust %}{{ robust.order }}{% else %}0{% endif %}, 1);
{%- if robust and robust.discrete %}
{{- m::body(r=robust.discrete) }}
{%- endif %}
s.xc = xc_next;
end
