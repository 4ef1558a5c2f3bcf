/* indirectmatte.sl - a matte surface lit by its lights and by one bounce of
 * diffuse light from the scene (indirectdiffuse(): the irradiance cache, or
 * brute force when "maxerror" is 0), and by caustics where its Attribute
 * "photon" "causticmap" names a photon map (caustic() gives nothing elsewhere).
 */

surface
indirectmatte(
    float Ka = 1;
    float Kd = 1;
    float samples = 256;
    float maxerror = -1)
{
    normal Nf = faceforward(normalize(N), I);

    Oi = Os;
    Ci = Os * Cs * (Ka * ambient() + Kd * (diffuse(Nf) + caustic(P, Nf) +
                    indirectdiffuse(P, Nf, samples, "maxerror", maxerror)));
}
