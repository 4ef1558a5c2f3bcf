/* previewmatte.sl - what reyes --preview --preview-gbuffer reyes renders in place of every
 * surface shader: the surface's colour and the direct light it reflects as a matte of that
 * colour (Cs x diffuse), with P and N as the REYES grid has them (displacement included).
 * Indirect light is what the preview adds from the irradiance cache.
 */

surface
previewmatte()
{
    normal Nf = faceforward(normalize(N), I);

    Oi = Os;
    Ci = Os * Cs * diffuse(Nf);
}
