/* mirror.sl - a perfect mirror: the colour that trace() sees along the
 * reflected ray, tinted by Kr, plus a little plastic-like highlight.
 */

surface
mirror(
    float Kr = 1;
    float Ks = 0.5;
    float roughness = 0.05)
{
    normal Nf = faceforward(normalize(N), I);
    vector V = -normalize(I);
    vector R = reflect(normalize(I), Nf);

    Oi = Os;
    Ci = Os * (Kr * Cs * trace(P, R) + Ks * specular(Nf, V, roughness));
}
